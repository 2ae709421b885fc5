//! `talus view RUN_DIR`: writes the run's replay page (crate talus-view) and, with `--serve`,
//! serves it on this machine only (127.0.0.1) until interrupted.
//!
//! The server answers GET requests for the page and nothing else: one file, no threads, so a
//! dozen lines of the standard library rather than a web framework.

use clap::Args;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `talus view`.
#[derive(Args, Debug)]
pub struct ViewArgs {
    /// Run folder (as written by `talus run`, with the frames observer).
    pub run_dir: PathBuf,
    /// Where to write the page (default: view.html in the run folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also serve the page on http://127.0.0.1:PORT/ until interrupted (Ctrl-C).
    #[arg(long)]
    pub serve: bool,
    /// Port of `--serve` (0: any free port; the address is printed).
    #[arg(long, default_value_t = 8000)]
    pub port: u16,
}

/// Runs `talus view`.
pub fn run(args: &ViewArgs) -> ExitCode {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.run_dir.join(talus_view::PAGE_FILE));
    let page = match talus_view::write(&args.run_dir, &out) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    println!(
        "{}: {} bricks, {} frames, {:.2} MB ({:.2} MB of run data)",
        out.display(),
        page.bricks,
        page.frames,
        page.html.len() as f64 / 1e6,
        page.data_bytes as f64 / 1e6
    );
    if !args.serve {
        return ExitCode::SUCCESS;
    }
    match serve(&page.html, args.port, &out) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// Serves `html` at `/` (and at its file name) on 127.0.0.1:`port` until the process ends.
fn serve(html: &str, port: u16, file: &Path) -> Result<(), String> {
    let listener = TcpListener::bind(("127.0.0.1", port))
        .map_err(|e| format!("cannot listen on 127.0.0.1:{port}: {e}"))?;
    let addr = listener.local_addr().map_err(|e| e.to_string())?;
    let name = file.file_name().map_or("".into(), |n| n.to_string_lossy());
    println!("serving on http://{addr}/ (Ctrl-C to stop)");
    // A test reading the address from a pipe must see it now.
    let _ = std::io::stdout().flush();
    for stream in listener.incoming() {
        let Ok(mut stream) = stream else { continue };
        let mut reader = BufReader::new(&stream);
        let mut line = String::new();
        if reader.read_line(&mut line).is_err() {
            continue;
        }
        // `GET /path HTTP/1.1`; the headers that follow are read to their end and not used
        // (closing on unread bytes would reset the connection before the browser reads).
        let mut header = String::new();
        while reader.read_line(&mut header).is_ok_and(|n| n > 2) {
            header.clear();
        }
        let mut parts = line.split_whitespace();
        let (method, path) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
        let path = path.split('?').next().unwrap_or("");
        let found = method == "GET" && (path == "/" || path.strip_prefix('/') == Some(&name));
        let (status, kind, body) = if found {
            ("200 OK", "text/html; charset=utf-8", html)
        } else {
            ("404 Not Found", "text/plain; charset=utf-8", "not found\n")
        };
        let head = format!(
            "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n\
             Cache-Control: no-store\r\nConnection: close\r\n\r\n",
            body.len()
        );
        let _ = stream
            .write_all(head.as_bytes())
            .and_then(|_| stream.write_all(body.as_bytes()));
    }
    Ok(())
}
