//! Thin entry point: the work is in `flip::cli`; any error exits with code 1.

fn main() {
    if let Err(e) = flip::cli::run() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
