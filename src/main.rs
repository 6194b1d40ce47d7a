//! The `flip` binary: the command line (`cli`, clap and anyhow) over the
//! library's typed stages; any error exits with code 1.

mod cli;

fn main() {
    if let Err(e) = cli::run() {
        eprintln!("error: {}", cli::message(&e));
        std::process::exit(1);
    }
}
