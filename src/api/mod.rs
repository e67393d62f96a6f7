//! The HTTP API (`flexasm serve`): the knowledge base over the SPARQL 1.1 Protocol, the Graph
//! Store HTTP Protocol and a JSON API for the import → plan → interpret → execute pipeline.
//!
//! It is the last stage: it serves the same [`KnowledgeBase`] the CLI uses (in memory unless
//! `--store DIR`), and every handler calls the same library functions the CLI calls, so the two
//! cannot drift apart. Oxigraph's queries block, so store work runs on tokio's blocking pool
//! ([`AppState::blocking`], and [`AppState::timed`] with a cancelling timeout for SPARQL), and
//! the async workers stay free to accept requests.
//!
//! | file | endpoints |
//! |---|---|
//! | [`sparql`] | `/sparql` (query), `/update` |
//! | [`graph_store`] | `/store?graph=IRI`, `/store?default` |
//! | [`assemblies`] | `/assemblies…`, `/health` |
//! | [`jobs`] | `/assemblies/{id}/execute`, `/jobs/{id}` |
//! | [`events`] | `/events` (server-sent events) |
//! | [`openapi`] | `/openapi.json` |
//! | [`problem`], [`request`], [`negotiate`], [`results_json`] | errors, request parsing, `Accept`, SELECT results as JSON |
//!
//! Reads are open. Raw writes (SPARQL Update, Graph Store PUT/POST/DELETE, replacing an
//! assembly) need the `--update-token`; the domain API's own writes (import of a new assembly,
//! plan, interpret, execute) are open, because they pass the same checks as the CLI.

pub mod assemblies;
pub mod events;
pub mod graph_store;
pub mod jobs;
pub mod negotiate;
pub mod openapi;
pub mod problem;
pub mod request;
pub mod results_json;
pub mod sparql;

use std::collections::{BTreeMap, HashMap};
use std::future::Future;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use axum::Router;
use oxigraph::sparql::CancellationToken;
use tokio::net::TcpListener;

use crate::backend::{ExecutionBackend, SymbolicBackend};
use crate::interpret::checks::Violation;
use crate::interpret::SkillSequence;
use crate::KnowledgeBase;
use problem::{ApiError, Kind};

/// Server settings (the `flexasm serve` options).
#[derive(Debug, Clone)]
pub struct Config {
    /// Bearer token that unlocks raw writes; `None`: raw writes are refused.
    pub update_token: Option<String>,
    /// Longest a SPARQL query or update may run before it is cancelled.
    pub query_timeout: Duration,
    /// Execute jobs queued or running at once; more are refused with 429.
    pub max_jobs: usize,
    /// Largest request body accepted, in bytes.
    pub body_limit: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            update_token: None,
            query_timeout: Duration::from_secs(30),
            max_jobs: 4,
            body_limit: 64 * 1024 * 1024,
        }
    }
}

/// Makes a fresh backend for one execute job.
pub type BackendFactory = Arc<dyn Fn() -> Box<dyn ExecutionBackend + Send> + Send + Sync>;

/// The backends execute jobs can run on, by name (`?backend=` of `/execute`).
#[derive(Clone)]
pub struct Backends(BTreeMap<String, BackendFactory>);

impl Default for Backends {
    /// The symbolic backend, under `symbolic` (the default of `/execute`).
    fn default() -> Self {
        let mut b = Backends(BTreeMap::new());
        b.add("symbolic", Arc::new(|| Box::new(SymbolicBackend::new())));
        b
    }
}

impl Backends {
    /// The backend every job uses unless it names another.
    pub const DEFAULT: &'static str = "symbolic";

    /// Adds (or replaces) a backend.
    pub fn add(&mut self, name: &str, factory: BackendFactory) {
        self.0.insert(name.to_string(), factory);
    }

    /// A new instance of backend `name`.
    pub fn make(&self, name: &str) -> Option<Box<dyn ExecutionBackend + Send>> {
        self.0.get(name).map(|f| f())
    }

    /// The names, sorted.
    pub fn names(&self) -> Vec<&str> {
        self.0.keys().map(String::as_str).collect()
    }
}

impl std::fmt::Debug for Backends {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.0.keys()).finish()
    }
}

/// An interpretation made by this server, kept for `/execute` (the dispatcher runs a
/// [`SkillSequence`], which the store holds only as individuals).
#[derive(Debug, Clone)]
pub struct Interpretation {
    /// The skills.
    pub sequence: SkillSequence,
    /// The experts' checks it fails (execute refuses while there are any).
    pub violations: Vec<Violation>,
}

/// What the server knows of an assembly beyond the store.
#[derive(Debug, Clone, Default)]
pub struct AssemblyRecord {
    /// Modelling-rule findings of the imported document; `None` if it came in as a graph.
    pub lint: Option<Vec<crate::lint::Finding>>,
    /// The latest interpretation, if any since the graph was last replaced.
    pub interpretation: Option<Arc<Interpretation>>,
}

struct Shared {
    kb: Arc<KnowledgeBase>,
    config: Config,
    backends: Backends,
    feed: events::Feed,
    jobs: jobs::Jobs,
    records: Mutex<HashMap<String, AssemblyRecord>>,
}

/// Everything a handler needs; cheap to clone (one `Arc`).
#[derive(Clone)]
pub struct AppState(Arc<Shared>);

impl AppState {
    /// A server over `kb` with `config` and the symbolic backend.
    pub fn new(kb: KnowledgeBase, config: Config) -> Self {
        Self::with_backends(kb, config, Backends::default())
    }

    /// A server over `kb` with `config` and these backends.
    pub fn with_backends(kb: KnowledgeBase, config: Config, backends: Backends) -> Self {
        AppState(Arc::new(Shared {
            kb: Arc::new(kb),
            config,
            backends,
            feed: events::Feed::default(),
            jobs: jobs::Jobs::default(),
            records: Mutex::new(HashMap::new()),
        }))
    }

    /// The knowledge base.
    pub fn kb(&self) -> &KnowledgeBase {
        &self.0.kb
    }

    /// The settings.
    pub fn config(&self) -> &Config {
        &self.0.config
    }

    /// The backends.
    pub fn backends(&self) -> &Backends {
        &self.0.backends
    }

    /// The change feed.
    pub fn feed(&self) -> &events::Feed {
        &self.0.feed
    }

    /// The execute jobs.
    pub fn jobs(&self) -> &jobs::Jobs {
        &self.0.jobs
    }

    /// The per-assembly records, by graph IRI.
    pub fn records(&self) -> MutexGuard<'_, HashMap<String, AssemblyRecord>> {
        // Records are replaced whole, never left half-written: a poisoned lock is still valid.
        self.0.records.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Forgets what the server knew of graph `iri` beyond the store (it was replaced or
    /// removed), keeping `lint` if given.
    pub fn reset_record(&self, iri: &str, lint: Option<Vec<crate::lint::Finding>>) {
        let mut records = self.records();
        match lint {
            Some(l) => {
                records.insert(
                    iri.to_string(),
                    AssemblyRecord {
                        lint: Some(l),
                        interpretation: None,
                    },
                );
            }
            None => {
                records.remove(iri);
            }
        }
    }

    /// Runs store work on the blocking pool, so the async workers keep serving.
    pub async fn blocking<T, F>(&self, f: F) -> Result<T, ApiError>
    where
        F: FnOnce(&AppState) -> Result<T, ApiError> + Send + 'static,
        T: Send + 'static,
    {
        let state = self.clone();
        tokio::task::spawn_blocking(move || f(&state))
            .await
            .map_err(|e| ApiError::internal("the store task failed", e))?
    }

    /// [`AppState::blocking`] with the query timeout: past it, `token` is cancelled (oxigraph
    /// stops evaluating, an update's transaction is not committed) and the client gets 503.
    pub async fn timed<T, F>(&self, token: CancellationToken, f: F) -> Result<T, ApiError>
    where
        F: FnOnce(&AppState) -> Result<T, ApiError> + Send + 'static,
        T: Send + 'static,
    {
        let limit = self.config().query_timeout;
        match tokio::time::timeout(limit, self.blocking(f)).await {
            Ok(result) => result,
            Err(_) => {
                token.cancel();
                Err(ApiError::new(
                    Kind::QueryTimeout,
                    format!("the query ran longer than the server's limit of {:.1} s and was cancelled (nothing was written); narrow it (LIMIT, more specific patterns), or restart the server with a larger --query-timeout", limit.as_secs_f64()),
                )
                .header(axum::http::header::RETRY_AFTER, "1"))
            }
        }
    }
}

/// The application: every route, the problem+json fallbacks and the body limit.
pub fn router(state: AppState) -> Router {
    let limit = state.config().body_limit;
    Router::new()
        .route("/sparql", get(sparql::query_get).post(sparql::query_post))
        .route("/update", post(sparql::update))
        .route(
            "/store",
            get(graph_store::get)
                .put(graph_store::put)
                .post(graph_store::post)
                .delete(graph_store::delete),
        )
        .route(
            "/assemblies",
            get(assemblies::list).post(assemblies::import),
        )
        .route("/assemblies/{id}", get(assemblies::show))
        .route(
            "/assemblies/{id}/plan",
            get(assemblies::plan_get).post(assemblies::plan_post),
        )
        .route("/assemblies/{id}/interpret", post(assemblies::interpret))
        .route("/assemblies/{id}/execute", post(jobs::execute))
        .route("/jobs/{id}", get(jobs::status))
        .route("/events", get(events::events))
        .route("/health", get(assemblies::health))
        .route("/openapi.json", get(openapi::handler))
        .fallback(problem::unknown_route)
        .method_not_allowed_fallback(problem::method_not_allowed)
        .layer(DefaultBodyLimit::max(limit))
        .layer(axum::middleware::map_response(problem::ensure_problem))
        .with_state(state)
}

/// Serves `state` on `listener` until `shutdown` completes; then open event streams are ended
/// and requests in flight finish.
pub async fn serve(
    listener: TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let s = state.clone();
    axum::serve(listener, router(state))
        .with_graceful_shutdown(async move {
            shutdown.await;
            s.feed().close();
        })
        .await
}

/// A server on a thread of its own, with its own multi-thread runtime: for programs embedding
/// the API, the tests and the load benchmark. Stopped gracefully when dropped.
pub struct Background {
    addr: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<JoinHandle<std::io::Result<()>>>,
}

impl Background {
    /// Binds `addr` (port 0: any free port) and serves `state` there.
    pub fn start(state: AppState, addr: SocketAddr) -> std::io::Result<Background> {
        let listener = std::net::TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("flexasm-http".into())
            .spawn(move || {
                tokio::runtime::Builder::new_multi_thread()
                    .enable_all()
                    .build()?
                    .block_on(async move {
                        let listener = TcpListener::from_std(listener)?;
                        serve(listener, state, async {
                            let _ = stopped.await;
                        })
                        .await
                    })
            })?;
        Ok(Background {
            addr,
            stop: Some(stop),
            thread: Some(thread),
        })
    }

    /// Where it listens.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Stops it (requests in flight finish) and reports how serving ended.
    pub fn stop(mut self) -> std::io::Result<()> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> std::io::Result<()> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        match self.thread.take() {
            Some(t) => t
                .join()
                .map_err(|_| std::io::Error::other("the server thread panicked"))?,
            None => Ok(()),
        }
    }
}

impl Drop for Background {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}
