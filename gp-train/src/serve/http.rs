//! The HTTP side: routes, the bounded pool, body limits and timeouts, and errors as JSON.
//! Every handler answers; none can take the server down (a panicking job is a 500).

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, HeaderValue, Method, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use serde::Serialize;
use tokio::sync::Semaphore;

use crate::error::{Error, Result};
use crate::serve::explorer::{Explorer, MAX_RENDER_SIZE};
use crate::serve::hosts::{check_host, AllowedHosts};
use crate::serve::layers::Layer;
use crate::serve::page;
use crate::serve::pool::Pool;
use crate::serve::query::Query;
use crate::serve::table::{environment_texels, parse_resolution, Encoding};
use crate::serve::{ApiError, ServeOptions};

/// How long a request body may take to arrive, whole.
const BODY_TIMEOUT: Duration = Duration::from_secs(10);
/// How long requests in flight may take to finish after SIGINT or SIGTERM.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(10);
/// How long a request's headers may take to arrive.
const HEADER_TIMEOUT: Duration = Duration::from_secs(10);
/// Connections open at once.
const MAX_CONNECTIONS: usize = 1024;

struct AppState {
    explorer: Arc<Explorer>,
    pool: Pool,
    /// Uploads being received or projected: each holds up to one MERL table in memory.
    uploads: Arc<Semaphore>,
    page_dir: Option<PathBuf>,
}

type Shared = State<Arc<AppState>>;

/// Serves the model at `model` with `options` until SIGINT or SIGTERM. `ready` gets the bound
/// address before the first request is taken (to print it).
pub fn serve(
    model: &Path,
    options: &ServeOptions,
    ready: impl FnOnce(SocketAddr) -> Result<()>,
) -> Result<()> {
    let upload_dir = std::env::temp_dir().join(format!("gpbrdf-serve-{}", std::process::id()));
    let explorer = Arc::new(Explorer::open(model, upload_dir.clone())?);
    let workers = options.workers.max(1);
    let state = Arc::new(AppState {
        explorer,
        pool: Pool::new(workers, options.queue),
        uploads: Arc::new(Semaphore::new(workers + 2)),
        page_dir: options.page_dir.clone(),
    });
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .max_blocking_threads(workers + 4)
        .enable_all()
        .build()
        .map_err(|e| Error::InvalidArgument(format!("cannot start the server's runtime: {e}")))?;
    let address = options.address();
    let served = runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(address).await.map_err(|e| {
            Error::InvalidArgument(format!("--host/--port: cannot bind {address}: {e}"))
        })?;
        let bound = listener
            .local_addr()
            .map_err(|e| Error::InvalidArgument(format!("{address}: {e}")))?;
        let terminated = termination()?;
        ready(bound)?;
        let app = router(state, AllowedHosts::for_address(bound));
        accept_until_terminated(listener, app, terminated).await;
        Ok(())
    });
    let _ = std::fs::remove_dir_all(&upload_dir);
    served
}

/// Serves each connection of `listener` with `app` until SIGINT or SIGTERM, then lets the
/// requests in flight finish (at most [`SHUTDOWN_GRACE`]). A connection whose request headers
/// take longer than [`HEADER_TIMEOUT`] is closed; at most [`MAX_CONNECTIONS`] are open at once
/// (further ones wait to be accepted).
async fn accept_until_terminated(
    listener: tokio::net::TcpListener,
    app: Router,
    terminated: impl std::future::Future<Output = ()>,
) {
    let mut http = hyper::server::conn::http1::Builder::new();
    http.timer(hyper_util::rt::TokioTimer::new())
        .header_read_timeout(HEADER_TIMEOUT);
    let graceful = hyper_util::server::graceful::GracefulShutdown::new();
    let open = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    tokio::pin!(terminated);
    loop {
        let slot = tokio::select! {
            slot = open.clone().acquire_owned() => match slot {
                Ok(slot) => slot,
                Err(_) => break,
            },
            () = &mut terminated => break,
        };
        let stream = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                // Out of file descriptors and the like: wait a moment rather than spin.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            () = &mut terminated => break,
        };
        let service = hyper_util::service::TowerToHyperService::new(app.clone());
        let connection = http.serve_connection(hyper_util::rt::TokioIo::new(stream), service);
        let connection = graceful.watch(connection);
        tokio::spawn(async move {
            let _slot = slot;
            let _ = connection.await;
        });
    }
    drop(listener);
    let _ = tokio::time::timeout(SHUTDOWN_GRACE, graceful.shutdown()).await;
}

/// SIGINT or SIGTERM, listened for from the moment this is made (before the address is
/// printed, so that a signal sent as soon as it is read is never the default one that kills).
fn termination() -> Result<impl std::future::Future<Output = ()>> {
    let listen =
        |e: std::io::Error| Error::InvalidArgument(format!("cannot listen for signals: {e}"));
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let mut interrupt = signal(SignalKind::interrupt()).map_err(listen)?;
        let mut term = signal(SignalKind::terminate()).map_err(listen)?;
        Ok(async move {
            tokio::select! {
                _ = interrupt.recv() => {}
                _ = term.recv() => {}
            }
        })
    }
    #[cfg(not(unix))]
    {
        let _ = listen;
        Ok(async {
            let _ = tokio::signal::ctrl_c().await;
        })
    }
}

fn router(state: Arc<AppState>, hosts: AllowedHosts) -> Router {
    Router::new()
        .route("/api/model", get(model).fallback(wrong_method))
        .route("/api/material", get(material).fallback(wrong_method))
        .route("/api/render.png", get(render).fallback(wrong_method))
        .route("/api/bake", get(bake).fallback(wrong_method))
        .route("/api/lobe", get(lobe).fallback(wrong_method))
        .route("/api/field", get(field).fallback(wrong_method))
        .route("/api/project", post(project).fallback(wrong_method))
        .route("/api/table", get(table).fallback(wrong_method))
        .route("/api/environment", get(environment).fallback(wrong_method))
        .fallback(asset)
        .with_state(state)
        .layer(axum::middleware::from_fn_with_state(hosts, check_host))
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let mut response = json_response(status, &serde_json::json!({ "error": self.message }));
        if status == StatusCode::SERVICE_UNAVAILABLE {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        }
        response
    }
}

fn json_response(status: StatusCode, value: &impl Serialize) -> Response {
    match serde_json::to_vec(value) {
        Ok(body) => (
            status,
            [
                (header::CONTENT_TYPE, "application/json"),
                (header::CACHE_CONTROL, "no-store"),
            ],
            body,
        )
            .into_response(),
        Err(e) => (
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("{{\"error\":\"{e}\"}}"),
        )
            .into_response(),
    }
}

fn answer<T: Serialize>(result: std::result::Result<T, ApiError>) -> Response {
    match result {
        Ok(value) => json_response(StatusCode::OK, &value),
        Err(e) => e.into_response(),
    }
}

fn bytes_answer(
    result: std::result::Result<Vec<u8>, ApiError>,
    content_type: &'static str,
    file_name: Option<String>,
) -> Response {
    match result {
        Ok(bytes) => {
            let mut response = (
                StatusCode::OK,
                [
                    (header::CONTENT_TYPE, content_type),
                    (header::CACHE_CONTROL, "no-store"),
                ],
                bytes,
            )
                .into_response();
            if let Some(value) = file_name
                .map(|name| format!("attachment; filename=\"{name}\""))
                .and_then(|v| HeaderValue::from_str(&v).ok())
            {
                response
                    .headers_mut()
                    .insert(header::CONTENT_DISPOSITION, value);
            }
            response
        }
        Err(e) => e.into_response(),
    }
}

/// The query of `uri` with `allowed` parameters and the latent point under `latent`.
fn latent_query(
    s: &AppState,
    uri: &Uri,
    allowed: &[&str],
) -> std::result::Result<(Query, Vec<f64>), ApiError> {
    let q = Query::parse(uri.query(), allowed).map_err(ApiError::bad_request)?;
    let latent = q
        .latent("latent", s.explorer.latent_dim())
        .map_err(ApiError::bad_request)?;
    Ok((q, latent))
}

async fn model(State(s): Shared, uri: Uri) -> Response {
    answer(
        Query::parse(uri.query(), &[])
            .map_err(ApiError::bad_request)
            .and_then(|_| s.explorer.summary()),
    )
}

async fn material(State(s): Shared, uri: Uri) -> Response {
    let run = async {
        let (_, latent) = latent_query(&s, &uri, &["latent"])?;
        let explorer = s.explorer.clone();
        s.pool.run(move || explorer.material(&latent)).await
    };
    answer(run.await)
}

async fn render(State(s): Shared, uri: Uri) -> Response {
    let run = async {
        let (q, latent) = latent_query(&s, &uri, &["latent", "size"])?;
        let size = q
            .count("size", 8..=MAX_RENDER_SIZE, 256)
            .map_err(ApiError::bad_request)?;
        let explorer = s.explorer.clone();
        s.pool.run(move || explorer.render_png(&latent, size)).await
    };
    bytes_answer(run.await, "image/png", None)
}

async fn bake(State(s): Shared, uri: Uri) -> Response {
    let run = async {
        let (q, latent) = latent_query(&s, &uri, &["latent", "capacity"])?;
        let capacity = q
            .count("capacity", 1..=gp_core::EXACT_CAPACITY, 256)
            .map_err(ApiError::bad_request)?;
        let explorer = s.explorer.clone();
        s.pool.run(move || explorer.bake(&latent, capacity)).await
    };
    bytes_answer(
        run.await,
        "application/octet-stream",
        Some("gpbrdf-material.binary".into()),
    )
}

/// Binary bytes and the two headers that describe them.
type Binary = (Vec<u8>, [(&'static str, String); 2]);

/// `application/octet-stream` bytes with the extra headers `headers`.
fn binary_answer(result: std::result::Result<Binary, ApiError>) -> Response {
    match result {
        Ok((bytes, headers)) => {
            let mut response = bytes_answer(Ok(bytes), "application/octet-stream", None);
            for (name, value) in headers {
                if let Ok(value) = HeaderValue::from_str(&value) {
                    response.headers_mut().insert(name, value);
                }
            }
            response
        }
        Err(e) => e.into_response(),
    }
}

async fn table(State(s): Shared, uri: Uri) -> Response {
    let run = async {
        let (q, latent) = latent_query(&s, &uri, &["latent", "resolution", "encoding"])?;
        let own = s.explorer.model()?.table_shape();
        let shape = parse_resolution(q.text("resolution"), own).map_err(ApiError::bad_request)?;
        let encoding = Encoding::parse(q.text("encoding")).map_err(ApiError::bad_request)?;
        let explorer = s.explorer.clone();
        let t = s
            .pool
            .run(move || explorer.table(&latent, shape, encoding))
            .await?;
        let shape = format!("{},{},{}", t.shape.theta_h, t.shape.theta_d, t.shape.phi_d);
        Ok((
            t.bytes,
            [
                ("x-table-shape", shape),
                ("x-table-encoding", t.encoding.name().to_string()),
            ],
        ))
    };
    binary_answer(run.await)
}

async fn environment(uri: Uri) -> Response {
    let run = || {
        let q = Query::parse(uri.query(), &["name"]).map_err(ApiError::bad_request)?;
        let (bytes, w, h) = environment_texels(q.text("name")).map_err(ApiError::bad_request)?;
        let size = format!("{w},{h}");
        Ok((
            bytes,
            [
                ("x-environment-size", size),
                ("x-environment-encoding", "f32".into()),
            ],
        ))
    };
    binary_answer(run())
}

async fn lobe(State(s): Shared, uri: Uri) -> Response {
    let run = async {
        let (q, latent) = latent_query(&s, &uri, &["latent", "theta_i"])?;
        let theta_i = q
            .number("theta_i", 0.0..=89.0, None)
            .map_err(ApiError::bad_request)?;
        let explorer = s.explorer.clone();
        s.pool.run(move || explorer.lobe(&latent, theta_i)).await
    };
    answer(run.await)
}

async fn field(State(s): Shared, uri: Uri) -> Response {
    let run = async {
        let (q, latent) = latent_query(&s, &uri, &["latent", "axes", "extent", "n", "layer"])?;
        let slice = s.explorer.slice(q.text("axes").unwrap_or("pc1,pc2"))?;
        let e = q.numbers("extent", 4).map_err(ApiError::bad_request)?;
        if !(e[0] < e[1] && e[2] < e[3]) {
            return Err(ApiError::bad_request(format!(
                "extent: {},{},{},{} needs U0 < U1 and V0 < V1",
                e[0], e[1], e[2], e[3]
            )));
        }
        let n = q.count("n", 2..=64, 32).map_err(ApiError::bad_request)?;
        let layer = match q.text("layer") {
            None | Some("sigma") => Layer::Sigma,
            Some("negative_energy") => Layer::NegativeEnergy,
            Some("albedo_excess") => Layer::AlbedoExcess,
            Some(other) => {
                return Err(ApiError::bad_request(format!(
                    "layer: {other:?} is not sigma, negative_energy or albedo_excess"
                )))
            }
        };
        let explorer = s.explorer.clone();
        let extent = [e[0], e[1], e[2], e[3]];
        s.pool
            .run(move || explorer.field(&latent, &slice, extent, n, layer))
            .await
    };
    answer(run.await)
}

async fn project(State(s): Shared, request: Request) -> Response {
    let run = async {
        let (parts, body) = request.into_parts();
        let q = Query::parse(parts.uri.query(), &["name"]).map_err(ApiError::bad_request)?;
        let name = q.text("name").unwrap_or("upload.binary").to_string();
        let limit = s.explorer.merl_bytes()?;
        let length = parts
            .headers
            .get(header::CONTENT_LENGTH)
            .ok_or_else(|| ApiError {
                status: 411,
                message: "body: Content-Length is required (a MERL file's size)".into(),
            })?
            .to_str()
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
            .ok_or_else(|| ApiError::bad_request("body: Content-Length is not a number".into()))?;
        if length > limit {
            return Err(ApiError {
                status: 413,
                message: format!(
                    "body of {length} bytes; a MERL table of this model is {limit} bytes"
                ),
            });
        }
        // One upload slot per body held in memory, taken before the body is read.
        let _slot = s
            .uploads
            .clone()
            .try_acquire_owned()
            .map_err(|_| ApiError {
                status: 503,
                message: "busy: other uploads are being projected; try again".into(),
            })?;
        let bytes = read_body(body, limit as usize).await?;
        let explorer = s.explorer.clone();
        s.pool.run(move || explorer.project(&name, &bytes)).await
    };
    answer(run.await)
}

async fn read_body(body: Body, limit: usize) -> std::result::Result<Vec<u8>, ApiError> {
    match tokio::time::timeout(BODY_TIMEOUT, axum::body::to_bytes(body, limit)).await {
        Err(_) => Err(ApiError {
            status: 408,
            message: format!("body: not complete within {} s", BODY_TIMEOUT.as_secs()),
        }),
        Ok(Err(e)) => Err(ApiError::bad_request(format!(
            "body: could not be read ({e})"
        ))),
        Ok(Ok(bytes)) => Ok(bytes.to_vec()),
    }
}

async fn wrong_method(method: Method, uri: Uri) -> Response {
    let allowed = if uri.path() == "/api/project" {
        "POST"
    } else {
        "GET"
    };
    let mut response = ApiError {
        status: 405,
        message: format!("{method} {}: use {allowed}", uri.path()),
    }
    .into_response();
    response
        .headers_mut()
        .insert(header::ALLOW, HeaderValue::from_static(allowed));
    response
}

async fn asset(State(s): Shared, method: Method, uri: Uri) -> Response {
    let Some(file) = page::find(uri.path()) else {
        return ApiError {
            status: 404,
            message: format!("no such page: {}", uri.path()),
        }
        .into_response();
    };
    if method != Method::GET && method != Method::HEAD {
        return wrong_method(method, uri).await;
    }
    match page::text(file, s.page_dir.as_deref()) {
        Ok(text) => (
            StatusCode::OK,
            [
                (header::CONTENT_TYPE, file.content_type),
                (header::CACHE_CONTROL, "no-cache"),
            ],
            text,
        )
            .into_response(),
        Err(e) => ApiError::internal(e).into_response(),
    }
}
