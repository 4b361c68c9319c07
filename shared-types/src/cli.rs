//! What every binary of the stack does the same way: logs to stderr, and errors turned into
//! one line and an exit code.

/// Logs to stderr through `tracing`, at `RUST_LOG` (default `info`), prefixed with nothing
/// but the level so a launcher can pass lines through with the process's name in front.
pub fn init_logging() {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .without_time()
        .try_init();
}

/// Ends the process: `Ok(code)` exits with `code`; an error prints
/// `program: error: <cause chain>` on one line and exits 1 (bad input, as every CLI of the
/// stack documents).
pub fn exit(program: &str, result: anyhow::Result<i32>) -> ! {
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("{program}: error: {}", chain.join(": "));
            std::process::exit(1)
        }
    }
}
