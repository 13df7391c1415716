//! # handpose-rerun
//!
//! The live 3-D view of the tracker in [Rerun](https://rerun.io): per frame the depth image, the
//! hand's voxels coloured by their forest label, the 17 fitted hulls at their poses, ICVL's
//! joints and the skeleton, and the fit error, hand scale and stage times as time series.
//!
//! - [`RerunView`] logs [`Snapshot`]s (`handpose_track::snapshot`) to any Rerun recording
//!   stream: a spawned or running viewer, or an `.rrd` file ([`open`]).
//! - The binary `handpose-rerun` reads snapshots from its standard input
//!   ([`SnapshotReader`]) and logs them: `cargo xtask track --rerun` (or `--rerun-save
//!   FILE.rrd`) runs it and writes what it tracks into it ([`Snapshot::write_to`]).
//!
//! Rerun's SDK is about 340 crates, so this crate is a workspace of its own, outside the main one.

mod error;
mod stream;
mod view;

pub use error::{Error, Result};
pub use handpose_track::snapshot::Snapshot;
pub use stream::SnapshotReader;
pub use view::{RerunView, layout, paths};

/// Where the view goes.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// A viewer listening on Rerun's default port, started from `rerun` on the PATH if none is.
    Viewer,
    /// A viewer (or server) at this gRPC URL, e.g. `rerun+http://127.0.0.1:9876/proxy`.
    Connect(String),
    /// An `.rrd` file, written as frames arrive.
    Save(std::path::PathBuf),
}

/// A recording stream for `target`, under the application id `handpose`, with the view's
/// layout ([`layout`]).
pub fn open(target: &Target) -> Result<re_sdk::RecordingStream> {
    let builder = re_sdk::RecordingStreamBuilder::new("handpose").with_blueprint(view::layout());
    Ok(match target {
        Target::Viewer => builder.spawn()?,
        Target::Connect(url) => builder.connect_grpc_opts(url.clone())?,
        Target::Save(path) => builder.save(path)?,
    })
}
