//! The change feed: every write made through the server gets the next store revision and is
//! announced as a server-sent event on `GET /events`.
//!
//! Revisions are assigned under the same lock that appends to the backlog, so they increase
//! strictly in the order clients see them. The last [`BACKLOG`] events are kept: a client that
//! reconnects with `Last-Event-ID: <revision>` (what browsers' `EventSource` sends by itself)
//! or `?since=<revision>` gets what it missed before the live events.

use std::collections::VecDeque;
use std::convert::Infallible;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::extract::{RawQuery, State};
use axum::http::HeaderMap;
use axum::response::sse::{Event as SseEvent, KeepAlive, Sse};
use axum::response::IntoResponse;
use futures_util::stream::{self, Stream};
use serde::Serialize;
use serde_json::Value;
use tokio::sync::{broadcast, watch};

use super::problem::{ApiError, Kind};
use super::request::query_params;
use super::AppState;

/// Events kept for reconnecting clients.
pub const BACKLOG: usize = 1024;

/// One announced change.
#[derive(Debug, Clone, Serialize)]
pub struct Event {
    /// Store revision after the change (1, 2, …).
    pub revision: u64,
    /// `import`, `plan`, `interpret`, `skill`, `execute`, `graph` or `update`.
    pub kind: &'static str,
    /// The assembly concerned, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub assembly: Option<String>,
    /// What changed (kind-specific).
    pub detail: Value,
}

struct Log {
    revision: u64,
    backlog: VecDeque<Arc<Event>>,
}

/// The revision counter, the backlog and the live channel.
pub struct Feed {
    log: Mutex<Log>,
    live: broadcast::Sender<Arc<Event>>,
    /// Set when the server shuts down, so open streams end and graceful shutdown can finish.
    closed: watch::Sender<bool>,
}

impl Default for Feed {
    fn default() -> Self {
        Feed {
            log: Mutex::new(Log {
                revision: 0,
                backlog: VecDeque::new(),
            }),
            live: broadcast::channel(BACKLOG).0,
            closed: watch::channel(false).0,
        }
    }
}

impl Feed {
    fn log(&self) -> std::sync::MutexGuard<'_, Log> {
        // A panic while holding the lock cannot leave the log inconsistent (one push, one pop).
        self.log.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Records a change and announces it; returns its revision.
    pub fn publish(&self, kind: &'static str, assembly: Option<&str>, detail: Value) -> u64 {
        let mut log = self.log();
        log.revision += 1;
        let event = Arc::new(Event {
            revision: log.revision,
            kind,
            assembly: assembly.map(str::to_string),
            detail,
        });
        if log.backlog.len() == BACKLOG {
            log.backlog.pop_front();
        }
        log.backlog.push_back(event.clone());
        // No subscriber is not an error: the event is in the backlog.
        let _ = self.live.send(event);
        log.revision
    }

    /// Ends every open event stream (at shutdown).
    pub fn close(&self) {
        self.closed.send_replace(true);
    }

    /// The current revision.
    pub fn revision(&self) -> u64 {
        self.log().revision
    }

    /// Events after `since` still in the backlog, and a receiver for the ones after those.
    fn subscribe(&self, since: u64) -> (VecDeque<Arc<Event>>, broadcast::Receiver<Arc<Event>>) {
        let log = self.log();
        let missed = log
            .backlog
            .iter()
            .filter(|e| e.revision > since)
            .cloned()
            .collect();
        (missed, self.live.subscribe())
    }
}

fn sse(e: &Event) -> SseEvent {
    SseEvent::default()
        .id(e.revision.to_string())
        .event(e.kind)
        .data(serde_json::to_string(e).unwrap_or_default())
}

/// What the stream still has to send.
struct Cursor {
    missed: VecDeque<Arc<Event>>,
    live: broadcast::Receiver<Arc<Event>>,
    closed: watch::Receiver<bool>,
    last: u64,
}

fn stream(cursor: Cursor) -> impl Stream<Item = Result<SseEvent, Infallible>> {
    stream::unfold(cursor, |mut c| async move {
        if let Some(e) = c.missed.pop_front() {
            c.last = e.revision;
            return Some((Ok(sse(&e)), c));
        }
        loop {
            if *c.closed.borrow() {
                return None;
            }
            let received = tokio::select! {
                r = c.live.recv() => r,
                _ = c.closed.changed() => return None,
            };
            match received {
                // Sent both to the backlog copy and live: skip what was replayed.
                Ok(e) if e.revision <= c.last => continue,
                Ok(e) => {
                    c.last = e.revision;
                    return Some((Ok(sse(&e)), c));
                }
                Err(broadcast::error::RecvError::Lagged(n)) => {
                    let note = SseEvent::default().event("lagged").data(format!(
                        "{{\"missed\":{n},\"fix\":\"reconnect with Last-Event-ID: {} to replay from the backlog\"}}",
                        c.last
                    ));
                    return Some((Ok(note), c));
                }
                Err(broadcast::error::RecvError::Closed) => return None,
            }
        }
    })
}

/// `GET /events`: the change feed as `text/event-stream`.
pub async fn events(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(query): RawQuery,
) -> Result<impl IntoResponse, ApiError> {
    let params = query_params(query.as_deref());
    let header = headers
        .get("last-event-id")
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let since = match (params.one("since")?, header.as_deref()) {
        (Some(s), _) | (None, Some(s)) => s.trim().parse::<u64>().map_err(|_| {
            ApiError::new(
                Kind::BadParameter,
                format!("`since` / Last-Event-ID `{s}` is not a revision number; give the `id` of the last event received"),
            )
        })?,
        (None, None) => state.feed().revision(),
    };
    let (missed, live) = state.feed().subscribe(since);
    let cursor = Cursor {
        missed,
        live,
        closed: state.feed().closed.subscribe(),
        last: since,
    };
    Ok(Sse::new(stream(cursor)).keep_alive(KeepAlive::new().interval(Duration::from_secs(15))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn revisions_increase_and_backlog_replays() {
        let feed = Feed::default();
        assert_eq!(feed.publish("import", Some("a"), Value::Null), 1);
        assert_eq!(feed.publish("plan", Some("a"), Value::Null), 2);
        let (missed, _) = feed.subscribe(1);
        assert_eq!(missed.iter().map(|e| e.revision).collect::<Vec<_>>(), [2]);
        for _ in 0..BACKLOG + 5 {
            feed.publish("graph", None, Value::Null);
        }
        let (missed, _) = feed.subscribe(0);
        assert_eq!(missed.len(), BACKLOG);
        assert_eq!(missed.back().unwrap().revision, feed.revision());
    }
}
