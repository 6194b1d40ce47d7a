//! Drawing for the tools' pictures: a pixel canvas that saves PNG, axis
//! ticks, colour maps. The flood maps (`flood::maps`) and the
//! `flip inspect --plot` chart both draw with it.

pub mod canvas;
pub mod colormap;
pub mod ticks;
