//! [`Fmu::validate_fmi3`]: what FMI 3.0 asks beyond the rules
//! [`Fmu::validate`] checks for both versions.
//!
//! The causality/variability/initial table, start values, units and
//! derivatives are checked as for FMI 2.0: for the variables of this crate
//! (no structural parameters, no clocks) the FMI 3.0 tables (section 2.4.7)
//! differ from the FMI 2.0 ones only for inputs, whose `initial` FMI 2.0
//! forbids and FMI 3.0 defaults to exact; the writer omits it, so both
//! read the same. What is left is the model structure (section 2.4.8).

use super::XmlError;
use crate::{Causality, Fmu, VarType, Variability, Variable};

impl Fmu {
    /// Checks everything [`Fmu::to_xml_fmi3`] checks, without writing: the
    /// first violation found is returned.
    ///
    /// Beyond [`Fmu::validate`]: exactly one independent variable; every
    /// continuous state local or an output; every event indicator a local
    /// continuous Real that is neither a state nor a state derivative
    /// (local, because FMI 3.0 lists every output among the InitialUnknowns
    /// and no event indicator there); and, with Model Exchange, as many
    /// event-indicator variables as `numberOfEventIndicators` of the FMI 2.0
    /// file, so that both files describe one indicator vector.
    pub fn validate_fmi3(&self) -> Result<(), XmlError> {
        self.validate()?;
        if !self
            .variables
            .iter()
            .any(|v| v.causality == Causality::Independent)
        {
            return Err(XmlError::MissingIndependent);
        }
        let states: Vec<usize> = self.variables.iter().filter_map(|v| v.derivative).collect();
        for &index in &states {
            // validate() has checked that the index is in ModelVariables
            let state = &self.variables[index - 1];
            if !matches!(state.causality, Causality::Local | Causality::Output) {
                return Err(XmlError::InvalidState {
                    variable: state.name.to_string(),
                    causality: state.causality,
                });
            }
        }
        for (i, v) in self.variables.iter().enumerate() {
            if v.event_indicator {
                check_event_indicator(v, states.contains(&(i + 1)))?;
            }
        }
        if let Some(me) = &self.model_exchange {
            let variables = self.variables.iter().filter(|v| v.event_indicator).count();
            if variables != me.number_of_event_indicators {
                return Err(XmlError::EventIndicatorCount {
                    declared: me.number_of_event_indicators,
                    variables,
                });
            }
        }
        Ok(())
    }
}

fn check_event_indicator(v: &Variable, is_state: bool) -> Result<(), XmlError> {
    let reason = if v.ty != VarType::Real || v.variability != Variability::Continuous {
        "it must be a continuous Real (Float64)"
    } else if v.causality != Causality::Local {
        "it must be local (FMI 3.0 lists outputs, and no event indicator, as InitialUnknowns)"
    } else if v.derivative.is_some() || is_state {
        "it must be neither a continuous state nor a state derivative"
    } else {
        return Ok(());
    };
    Err(XmlError::InvalidEventIndicator {
        variable: v.name.to_string(),
        reason: reason.to_string(),
    })
}
