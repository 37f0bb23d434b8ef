//! The square-wave road as the run sees it: the time events of its edges
//! (docs/MODEL.md section 4), the road heights of the solver's last step,
//! and the step size that worked after the last edge.

use crate::road::{EdgeTracker, SquareWave};
use sim_base::blob::{BlobError, Reader, Writer};

/// Road edges and what the stepping keeps of them.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RoadEdges {
    /// the square wave's edges (none with an external road)
    pub(super) edges: Option<EdgeTracker>,
    /// road heights during the solver's last step
    pub(super) seg: [f64; 4],
    /// first step size accepted after the last edge (0: none yet): every
    /// edge kicks the wheels alike, so the next one starts with it
    pub(super) h_after: f64,
    /// an edge was crossed and the step after it is still to be taken
    pub(super) pending: bool,
}

impl RoadEdges {
    pub(super) fn new(edges: Option<EdgeTracker>) -> RoadEdges {
        RoadEdges {
            edges,
            seg: [0.0; 4],
            h_after: 0.0,
            pending: false,
        }
    }

    pub(super) fn save(&self, w: &mut Writer) {
        w.bool(self.edges.is_some());
        if let Some(e) = &self.edges {
            e.save(w);
        }
        w.f64s(&self.seg);
        w.f64(self.h_after);
        w.bool(self.pending);
    }

    /// The inverse of [`RoadEdges::save`], on the wave of `wave`.
    pub(super) fn load(wave: &SquareWave, r: &mut Reader) -> Result<RoadEdges, BlobError> {
        let edges = if r.bool()? {
            Some(EdgeTracker::load(wave, r)?)
        } else {
            None
        };
        let seg: [f64; 4] = r.f64s()?;
        let h_after = r.f64()?;
        let pending = r.bool()?;
        if !(seg.iter().all(|v| v.is_finite()) && h_after.is_finite() && h_after >= 0.0) {
            return Err(BlobError::Invalid("road state"));
        }
        Ok(RoadEdges {
            edges,
            seg,
            h_after,
            pending,
        })
    }
}
