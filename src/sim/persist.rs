//! Saving and loading a run (FMU state serialization): each part writes
//! and checks its own fields, in the order below; the configuration is
//! saved by the caller's table.

use super::*;

impl<const N: usize> Run<N> {
    /// Saves everything that affects the rest of the run.
    pub fn save(&self, w: &mut Writer) {
        self.inputs.save(w);
        self.stepper.save(w);
        self.road.save(w);
        self.stats.save(w);
        self.reversals.save(w);
        self.tires.save(w);
        self.now.save(w, &self.state_now());
        w.bool(self.inputs_changed);
        w.bool(self.started);
    }

    /// The inverse of [`Run::save`], for a configuration read before it;
    /// refuses a configuration the run would refuse, by name.
    pub fn load(cfg: Config, r: &mut Reader) -> Result<Run<N>, BlobError> {
        cfg.validate().map_err(BlobError::Parameter)?;
        let mut sim = Run::new(cfg);
        sim.inputs = Inputs::load(r)?;
        sim.stepper = Stepper::load(r)?;
        sim.road = RoadEdges::load(&sim.cfg.wave, r)?;
        sim.stats = Window::load(r)?;
        sim.reversals = Reversals::load(r)?;
        sim.tires = Indicators::load(r)?;
        sim.now = Now::load(r)?;
        sim.inputs_changed = r.bool()?;
        sim.started = r.bool()?;
        if sim.started {
            // a function of the parameters alone, as at the start
            sim.modes = Arc::new(Modes::of(&sim.car));
        }
        // the parts agree with each other: a square-wave run has its edges,
        // and the solver is at or past the current point and the statistics
        let square = sim.cfg.road_mode == RoadMode::SquareWave;
        if sim.road.edges.is_some() != (square && sim.started)
            || sim.stepper.t() < sim.now.t
            || sim.stats.tracked_to > sim.stepper.t()
        {
            return Err(BlobError::Invalid("run state"));
        }
        Ok(sim)
    }
}
