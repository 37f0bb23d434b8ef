//! Saving and loading a run (FMU state serialization).

use super::*;

impl Sim {
    /// Saves everything that affects the rest of the run (FMU state
    /// serialization); the configuration is saved by the caller's table.
    pub fn save(&self, w: &mut Writer) {
        for r in self.inputs.road.iter().chain(&self.inputs.f_act) {
            r.save(w);
        }
        self.stepper.save(w);
        w.bool(self.edges.is_some());
        if let Some(e) = &self.edges {
            e.save(w);
        }
        w.bool(self.stats.open);
        w.f64s(&self.stats.max);
        for j in 0..4 {
            w.bool(self.du_sign[j]);
            w.bool(self.du_skip[j]);
        }
        w.f64(self.h_after_edge);
        w.bool(self.edge_pending);
        w.f64(self.h_pre);
        w.f64(self.h_post);
        w.f64(self.kink.t_star);
        w.f64(self.kink.c);
        w.f64(self.kink.h_ref);
        w.f64(self.t_now);
        w.f64s(&self.state_now());
        w.f64s(&self.road_seg);
        w.f64(self.tracked_to);
        w.bool(self.inputs_changed);
        w.bool(self.started);
    }

    /// The inverse of [`Sim::save`], for a configuration read before it.
    pub fn load(cfg: Config, r: &mut Reader) -> Result<Sim, BlobError> {
        cfg.validate()
            .map_err(|_| BlobError::Invalid("parameter set"))?;
        let mut sim = Sim::new(cfg);
        for k in 0..8 {
            let ramp = Ramp::load(r)?;
            if k < 4 {
                sim.inputs.road[k] = ramp;
            } else {
                sim.inputs.f_act[k - 4] = ramp;
            }
        }
        sim.stepper = Stepper::load(r)?;
        sim.edges = if r.bool()? {
            Some(EdgeTracker::load(&sim.cfg.wave, r)?)
        } else {
            None
        };
        sim.stats.open = r.bool()?;
        sim.stats.max = r.f64s()?;
        for j in 0..4 {
            sim.du_sign[j] = r.bool()?;
            sim.du_skip[j] = r.bool()?;
        }
        sim.h_after_edge = r.f64()?;
        sim.edge_pending = r.bool()?;
        sim.h_pre = r.f64()?;
        sim.h_post = r.f64()?;
        sim.kink = KinkGrowth {
            t_star: r.f64()?,
            c: r.f64()?,
            h_ref: r.f64()?,
        };
        sim.t_now = r.f64()?;
        sim.x_now = r.f64s()?;
        sim.x_now_valid = true;
        sim.road_seg = r.f64s()?;
        sim.tracked_to = r.f64()?;
        sim.inputs_changed = r.bool()?;
        sim.started = r.bool()?;
        let square = sim.cfg.road_mode == RoadMode::SquareWave as i32;
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let scalars = [
            sim.h_after_edge,
            sim.h_pre,
            sim.h_post,
            sim.kink.c,
            sim.kink.h_ref,
            sim.t_now,
            sim.tracked_to,
            sim.kink.t_star,
        ];
        if sim.edges.is_some() != (square && sim.started)
            || !finite(&scalars)
            || scalars[..5].iter().any(|&h| h < 0.0)
            || !finite(&sim.x_now)
            || !finite(&sim.stats.max)
            || sim.stats.max.iter().any(|&m| m < 0.0)
            || !finite(&sim.road_seg)
            || sim.stepper.t() < sim.t_now
            || sim.tracked_to > sim.stepper.t()
        {
            return Err(BlobError::Invalid("run state"));
        }
        Ok(sim)
    }
}
