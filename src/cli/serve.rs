//! `flexasm serve`: the HTTP API over the store the other commands use (in memory unless
//! `--store DIR`). Prints the address it listens on (so `--addr 127.0.0.1:0` is usable by
//! scripts) and stops on Ctrl-C or SIGTERM, letting requests in flight finish.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use flexasm::api::{self, AppState, Config};
use flexasm::error::{Error, Result};
use flexasm::KnowledgeBase;

/// Arguments of `flexasm serve`.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// Address to listen on (port 0: any free port; the chosen address is printed).
    #[arg(long, default_value = "127.0.0.1:7878")]
    addr: SocketAddr,
    /// Bearer token unlocking raw writes (SPARQL Update, Graph Store PUT/POST/DELETE, replacing
    /// an assembly). Without it those are refused with 403.
    #[arg(long, env = "FLEXASM_UPDATE_TOKEN", hide_env_values = true)]
    update_token: Option<String>,
    /// Seconds a SPARQL query or update may run before it is cancelled.
    #[arg(long, default_value_t = 30.0)]
    query_timeout: f64,
    /// Execute jobs queued or running at once (more are refused with 429).
    #[arg(long, default_value_t = 4)]
    max_jobs: usize,
    /// Largest request body accepted, in bytes.
    #[arg(long, default_value_t = 64 * 1024 * 1024)]
    body_limit: usize,
    /// Documents or graphs to import before serving (as POST /assemblies would).
    #[arg(long, value_name = "FILE")]
    load: Vec<PathBuf>,
}

/// Runs the server until interrupted.
pub fn serve(kb: KnowledgeBase, args: ServeArgs) -> Result<i32> {
    if !(args.query_timeout > 0.0 && args.query_timeout.is_finite()) {
        return Err(Error::Usage(format!(
            "--query-timeout {} must be a positive number of seconds",
            args.query_timeout
        )));
    }
    if args.max_jobs == 0 {
        return Err(Error::Usage("--max-jobs must be at least 1".into()));
    }
    let config = Config {
        update_token: args.update_token.filter(|t| !t.is_empty()),
        query_timeout: Duration::from_secs_f64(args.query_timeout),
        max_jobs: args.max_jobs,
        body_limit: args.body_limit,
    };
    let state = AppState::new(kb, config);
    for file in &args.load {
        let s = api::assemblies::load_file(&state, file)?;
        println!(
            "loaded {} as /assemblies/{} ({} triples)",
            file.display(),
            s.name,
            s.triples
        );
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| Error::Usage(format!("starting the runtime: {e}")))?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(args.addr)
            .await
            .map_err(|e| Error::Usage(format!("cannot listen on {}: {e}", args.addr)))?;
        let local = listener
            .local_addr()
            .map_err(|e| Error::Usage(format!("the listening address: {e}")))?;
        println!(
            "flexasm serving http://{local} (GET /openapi.json describes the API; Ctrl-C stops)"
        );
        api::serve(listener, state, shutdown_signal())
            .await
            .map_err(|e| Error::Usage(format!("serving: {e}")))
    })?;
    Ok(0)
}

/// Ctrl-C, or SIGTERM on Unix (what `kill` and service managers send).
async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    {
        let mut term =
            match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(s) => s,
                Err(_) => return ctrl_c.await,
            };
        tokio::select! {
            _ = ctrl_c => {},
            _ = term.recv() => {},
        }
    }
    #[cfg(not(unix))]
    ctrl_c.await;
}
