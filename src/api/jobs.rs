//! Execute jobs: `POST /assemblies/{id}/execute` runs the dispatcher on a backend in a
//! background blocking task and answers 202 at once; `GET /jobs/{id}` reports its progress.
//!
//! Progress comes through the backend trait: the job wraps its backend in [`Progress`], which
//! sees every command the dispatcher sends, so the dispatcher itself knows nothing of HTTP. At
//! most `--max-jobs` jobs are queued or running (more get 429), and one assembly runs one job at
//! a time (its world-state graph is shared).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};

use axum::extract::{Path as UrlPath, RawQuery, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;
use serde_json::json;

use super::problem::{ApiError, Kind};
use super::request::query_params;
use super::{AppState, Backends};
use crate::backend::{Command, ExecutionBackend, Failure, Observation, Scene};
use crate::dispatch::{self, describe};

/// Finished jobs kept for `GET /jobs/{id}`; older ones are forgotten first.
pub const KEEP_FINISHED: usize = 256;

/// Where a job is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JobState {
    /// Accepted, waiting for a blocking thread.
    Queued,
    /// The dispatcher is running.
    Running,
    /// Every skill ran, every precondition and effect held.
    Done,
    /// Dispatching stopped (a precondition, an effect or the backend) or could not start, or it
    /// went on with parts the backend could not take left out (`errors` names them).
    Failed,
}

/// The skill a running job is at.
#[derive(Debug, Clone, Serialize)]
pub struct CurrentSkill {
    /// 1-based skill index.
    pub index: usize,
    /// The command in words.
    pub skill: String,
}

/// What `GET /jobs/{id}` reports.
#[derive(Debug, Clone, Serialize)]
pub struct Job {
    /// Job id.
    pub id: u64,
    /// Assembly id.
    pub assembly: String,
    /// Backend name.
    pub backend: String,
    /// Where the job is.
    pub state: JobState,
    /// Skills carried out or skipped so far.
    pub skills_done: usize,
    /// Skills in the sequence.
    pub skills_total: usize,
    /// The skill being executed, while running.
    pub current_skill: Option<CurrentSkill>,
    /// Why the job failed (empty unless failed).
    pub errors: Vec<String>,
    /// The world state when dispatching stopped, one fact per line.
    pub state_at_stop: Vec<String>,
    /// Store revision when the job finished.
    pub revision: Option<u64>,
}

impl Job {
    fn active(&self) -> bool {
        matches!(self.state, JobState::Queued | JobState::Running)
    }
}

/// The job table.
#[derive(Default)]
pub struct Jobs {
    table: Mutex<BTreeMap<u64, Job>>,
}

impl Jobs {
    fn table(&self) -> MutexGuard<'_, BTreeMap<u64, Job>> {
        // Every update replaces fields of one job: a poisoned table is still consistent.
        self.table.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Jobs queued or running.
    pub fn active(&self) -> usize {
        self.table().values().filter(|j| j.active()).count()
    }

    /// A job's report.
    pub fn get(&self, id: u64) -> Option<Job> {
        self.table().get(&id).cloned()
    }

    fn update(&self, id: u64, f: impl FnOnce(&mut Job)) {
        if let Some(job) = self.table().get_mut(&id) {
            f(job);
        }
    }

    /// Admits a job for `assembly` if a slot is free and the assembly is not running one.
    fn admit(
        &self,
        max: usize,
        assembly: &str,
        backend: &str,
        total: usize,
    ) -> Result<u64, ApiError> {
        let mut table = self.table();
        if let Some(j) = table
            .values()
            .find(|j| j.active() && j.assembly == assembly)
        {
            return Err(ApiError::new(
                Kind::JobRunning,
                format!("assembly `{assembly}` is being executed by job {}; wait for GET /jobs/{} to say done or failed", j.id, j.id),
            ));
        }
        if table.values().filter(|j| j.active()).count() >= max {
            return Err(ApiError::new(
                Kind::TooManyJobs,
                format!("{max} execute jobs are queued or running, the server's limit (--max-jobs); retry when one has finished"),
            )
            .header(header::RETRY_AFTER, "1"));
        }
        let id = table.keys().next_back().map_or(1, |k| k + 1);
        table.insert(
            id,
            Job {
                id,
                assembly: assembly.to_string(),
                backend: backend.to_string(),
                state: JobState::Queued,
                skills_done: 0,
                skills_total: total,
                current_skill: None,
                errors: Vec::new(),
                state_at_stop: Vec::new(),
                revision: None,
            },
        );
        let finished: Vec<u64> = table
            .values()
            .filter(|j| !j.active())
            .map(|j| j.id)
            .collect();
        for old in finished
            .iter()
            .take(finished.len().saturating_sub(KEEP_FINISHED))
        {
            table.remove(old);
        }
        Ok(id)
    }
}

/// A backend that reports each command to the job table and the change feed.
pub struct Progress {
    inner: Box<dyn ExecutionBackend + Send>,
    state: AppState,
    job: u64,
    assembly: String,
}

impl ExecutionBackend for Progress {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn reset(&mut self, scene: &Scene) -> Result<(), Failure> {
        self.inner.reset(scene)
    }

    fn execute(&mut self, command: &Command) -> Result<Observation, Failure> {
        let skill = describe(command);
        let index = command.index;
        self.state.jobs().update(self.job, |j| {
            // Skills before this one ran or were skipped (multi-contact placeholders).
            j.skills_done = index.saturating_sub(1);
            j.current_skill = Some(CurrentSkill {
                index,
                skill: skill.clone(),
            });
        });
        let result = self.inner.execute(command);
        let outcome = match &result {
            Ok(_) => {
                self.state
                    .jobs()
                    .update(self.job, |j| j.skills_done = index);
                "ok".to_string()
            }
            Err(f) => f.to_string(),
        };
        self.state.feed().publish(
            "skill",
            Some(&self.assembly),
            json!({"job": self.job, "index": index, "skill": skill, "outcome": outcome}),
        );
        result
    }
}

/// `POST /assemblies/{id}/execute?backend=symbolic`: 202 with the job id.
pub async fn execute(
    State(state): State<AppState>,
    UrlPath(id): UrlPath<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let params = query_params(raw.as_deref());
    let backend_name = params
        .one("backend")?
        .unwrap_or(Backends::DEFAULT)
        .to_string();
    let Some(backend) = state.backends().make(&backend_name) else {
        return Err(ApiError::new(
            Kind::UnknownBackend,
            format!(
                "no backend `{backend_name}`; this server has {}",
                state.backends().names().join(", ")
            ),
        ));
    };
    let graph = state.kb().resolve_assembly(&id)?;
    let interpretation = state
        .records()
        .get(graph.as_str())
        .and_then(|r| r.interpretation.clone())
        .ok_or_else(|| {
            ApiError::new(
                Kind::NotInterpreted,
                format!("assembly `{id}` has no interpretation in this server; POST /assemblies/{id}/plan, then POST /assemblies/{id}/interpret, then execute"),
            )
        })?;
    if let Some(v) = interpretation.violations.first() {
        return Err(ApiError::new(
            Kind::ChecksFailed,
            format!("the interpretation of `{id}` fails {} of the experts' checks (first: skill {}: {} [{}]); fix the assembly or interpret again", interpretation.violations.len(), v.skill, v.message, v.check),
        ));
    }
    let total = interpretation.sequence.skills.len();
    let job = state
        .jobs()
        .admit(state.config().max_jobs, &id, &backend_name, total)?;
    let progress = Progress {
        inner: backend,
        state: state.clone(),
        job,
        assembly: id.clone(),
    };
    let runner = state.clone();
    tokio::task::spawn_blocking(move || run(runner, graph, interpretation, progress));
    let location = HeaderValue::from_str(&format!("/jobs/{job}"))
        .map_err(|e| ApiError::internal("the Location header", e))?;
    Ok((
        StatusCode::ACCEPTED,
        [(header::LOCATION, location)],
        Json(json!({"job": job, "state": JobState::Queued, "status": format!("/jobs/{job}"), "skills_total": total})),
    )
        .into_response())
}

/// The job's body: dispatch, then the final state (a panic in a backend fails the job).
fn run(
    state: AppState,
    graph: oxigraph::model::NamedNode,
    interpretation: Arc<super::Interpretation>,
    mut progress: Progress,
) {
    let job = progress.job;
    let assembly = progress.assembly.clone();
    state.jobs().update(job, |j| j.state = JobState::Running);
    let progressed = || state.jobs().get(job).map_or(0, |j| j.skills_done);
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        dispatch::dispatch(state.kb(), &graph, &interpretation.sequence, &mut progress)
    }));
    let (final_state, errors, facts, done) = match result {
        Ok(Ok(report)) => {
            let done = report.records.len();
            // Parts the backend could not take were left out and the rest ran: the job did
            // not do everything, and says which.
            let left_out: Vec<String> = (report.left_out.iter())
                .map(|l| format!("skill {}: {} left out: {}", l.at, l.part, l.why))
                .collect();
            let ok = (report.records.iter())
                .filter(|r| r.outcome == "ok" || r.outcome.starts_with("skipped"))
                .count();
            match report.stop {
                None if !left_out.is_empty() => (JobState::Failed, left_out, Vec::new(), ok),
                None => (JobState::Done, Vec::new(), Vec::new(), done),
                Some(stop) => (
                    JobState::Failed,
                    vec![format!(
                        "skill {} ({}) stopped: {}",
                        stop.index, stop.skill, stop.reason
                    )],
                    stop.state,
                    stop.index.saturating_sub(1),
                ),
            }
        }
        Ok(Err(e)) => (
            JobState::Failed,
            vec![e.to_string()],
            Vec::new(),
            progressed(),
        ),
        Err(_) => (
            JobState::Failed,
            vec!["the backend panicked; this is a bug in the backend".to_string()],
            Vec::new(),
            progressed(),
        ),
    };
    let revision = state.feed().publish(
        "execute",
        Some(&assembly),
        json!({"job": job, "state": final_state, "skills_done": done, "errors": errors}),
    );
    state.jobs().update(job, |j| {
        j.state = final_state;
        j.skills_done = done;
        if final_state == JobState::Done {
            j.current_skill = None;
        }
        j.errors = errors;
        j.state_at_stop = facts;
        j.revision = Some(revision);
    });
}

/// `GET /jobs/{id}`.
pub async fn status(
    State(state): State<AppState>,
    UrlPath(id): UrlPath<String>,
) -> Result<Json<Job>, ApiError> {
    let unknown = || {
        ApiError::new(
            Kind::UnknownJob,
            format!("no job `{id}` (ids are the numbers POST /assemblies/{{id}}/execute returns; finished jobs are kept for the last {KEEP_FINISHED})"),
        )
    };
    let n: u64 = id.parse().map_err(|_| unknown())?;
    state.jobs().get(n).map(Json).ok_or_else(unknown)
}
