//! [`Fmu::to_xml_fmi3`]: the FMI 3.0 modelDescription.xml text, from the
//! same [`Fmu`] as the FMI 2.0 file.
//!
//! What differs from FMI 2.0: the root carries `instantiationToken` (the
//! same string as the FMI 2.0 `guid`) and no `numberOfEventIndicators`;
//! the capability flags are spelled `...FMUState` and FMI 3.0 has its own
//! set (no canInterpolateInputs, canRunAsynchronuously or
//! canNotUseMemoryManagementFunctions; early return, intermediate update
//! and event mode instead); a variable is one element named by its type
//! (`Float64`, `Int32`, `Boolean`) with every attribute on it; `derivative`
//! is the value reference of the state, not its index; and ModelStructure
//! lists value references, with the event indicators in `<EventIndicator>`.

use std::io;

use quick_xml::Writer;

use super::write::{
    bool_str, document, element, int_str, real_str, write_default_experiment, write_log_categories,
    write_units,
};
use super::XmlError;
use crate::{Fmu, VarType};

impl Fmu {
    /// The complete FMI 3.0 modelDescription.xml of this interface (with a
    /// ModelExchange element when it has one), after
    /// [`Fmu::validate_fmi3`]. Value references, names, units and start
    /// values are those of [`Fmu::to_xml`]; `generation_date_and_time` as
    /// there.
    pub fn to_xml_fmi3(&self, generation_date_and_time: &str) -> Result<String, XmlError> {
        self.validate_fmi3()?;
        document(generation_date_and_time, |w| {
            self.write_root3(w, generation_date_and_time)
        })
    }

    fn write_root3(&self, w: &mut Writer<Vec<u8>>, date: &str) -> io::Result<()> {
        let mut attrs: Vec<(&str, String)> = vec![
            ("fmiVersion", "3.0".into()),
            ("modelName", self.model_name.into()),
            ("instantiationToken", self.guid()),
        ];
        attrs.extend(self.optional_root_attributes(date));
        element(w, "fmiModelDescription", &attrs, true).write_inner_content(|w| {
            // the schema wants ModelExchange before CoSimulation
            if let Some(me) = &self.model_exchange {
                let mut a = common_flags(
                    me.model_identifier,
                    me.can_get_and_set_fmu_state,
                    me.can_serialize_fmu_state,
                );
                a.extend([
                    // as in FMI 2.0: the model takes each completed step
                    // as a point of the trajectory (Exchange::completed_step)
                    ("needsCompletedIntegratorStep", bool_str(true)),
                    ("providesEvaluateDiscreteStates", bool_str(false)),
                ]);
                element(w, "ModelExchange", &a, true).write_empty()?;
            }
            let cs = &self.co_simulation;
            let mut a = common_flags(
                cs.model_identifier,
                cs.can_get_and_set_fmu_state,
                cs.can_serialize_fmu_state,
            );
            a.extend([
                (
                    "canHandleVariableCommunicationStepSize",
                    bool_str(cs.can_handle_variable_communication_step_size),
                ),
                (
                    "maxOutputDerivativeOrder",
                    cs.max_output_derivative_order.to_string(),
                ),
                // as fmi2DoStep, fmi3DoStep handles events inside and
                // returns at the end of the step: none of these modes
                ("providesIntermediateUpdate", bool_str(false)),
                ("mightReturnEarlyFromDoStep", bool_str(false)),
                ("canReturnEarlyAfterIntermediateUpdate", bool_str(false)),
                ("hasEventMode", bool_str(false)),
            ]);
            element(w, "CoSimulation", &a, true).write_empty()?;

            write_units(w, &self.units)?;
            write_log_categories(w, &self.log_categories)?;
            write_default_experiment(w, &self.default_experiment)?;
            w.create_element("ModelVariables")
                .write_inner_content(|w| self.write_variables3(w))?;
            self.write_model_structure3(w)
        })?;
        Ok(())
    }

    fn write_variables3(&self, w: &mut Writer<Vec<u8>>) -> io::Result<()> {
        for v in &self.variables {
            let mut a: Vec<(&str, String)> = vec![
                ("name", v.name.to_string()),
                ("valueReference", v.value_reference.to_string()),
            ];
            if !v.description.is_empty() {
                a.push(("description", v.description.to_string()));
            }
            a.push(("causality", v.causality.as_str().into()));
            a.push(("variability", v.variability.as_str().into()));
            if let Some(initial) = v.initial {
                a.push(("initial", initial.as_str().into()));
            }
            match v.ty {
                VarType::Real => {
                    if !v.unit.is_empty() {
                        a.push(("unit", v.unit.into()));
                    }
                    if !v.display_unit.is_empty() {
                        a.push(("displayUnit", v.display_unit.into()));
                    }
                    a.extend(v.min.map(|x| ("min", real_str(x))));
                    a.extend(v.max.map(|x| ("max", real_str(x))));
                    a.extend(v.start.map(|x| ("start", real_str(x))));
                    // validate() has checked that the index is in ModelVariables
                    let state_vr = |i: usize| self.variables[i - 1].value_reference;
                    a.extend(
                        v.derivative
                            .map(|i| ("derivative", state_vr(i).to_string())),
                    );
                }
                VarType::Integer => {
                    a.extend(v.min.map(|x| ("min", int_str(x))));
                    a.extend(v.max.map(|x| ("max", int_str(x))));
                    a.extend(v.start.map(|x| ("start", int_str(x))));
                }
                VarType::Boolean => {
                    a.extend(v.start.map(|x| ("start", bool_str(x != 0.0))));
                }
            }
            element(w, v.ty.as_fmi3_str(), &a, false).write_empty()?;
        }
        Ok(())
    }

    /// Output, ContinuousStateDerivative, InitialUnknown and EventIndicator
    /// (the schema's order), by value reference. Like the FMI 2.0 file,
    /// no `dependencies`: an importer then assumes every known may matter.
    fn write_model_structure3(&self, w: &mut Writer<Vec<u8>>) -> io::Result<()> {
        let lists = [
            ("Output", self.output_indices()),
            ("ContinuousStateDerivative", self.derivative_indices()),
            ("InitialUnknown", self.initial_unknown_indices()),
            ("EventIndicator", self.event_indicator_indices()),
        ];
        if lists.iter().all(|(_, indices)| indices.is_empty()) {
            w.create_element("ModelStructure").write_empty()?;
            return Ok(());
        }
        w.create_element("ModelStructure")
            .write_inner_content(|w| {
                for (tag, indices) in &lists {
                    for &i in indices {
                        let vr = self.variables[i - 1].value_reference;
                        element(w, tag, &[("valueReference", vr.to_string())], false)
                            .write_empty()?;
                    }
                }
                Ok(())
            })?;
        Ok(())
    }
}

/// The attributes every FMI 3.0 interface element has (section 2.4.2), in
/// the order of the schema; the ones this crate never claims are written
/// `false` explicitly, as the FMI 2.0 file does.
fn common_flags(
    model_identifier: &str,
    can_get_and_set_fmu_state: bool,
    can_serialize_fmu_state: bool,
) -> Vec<(&'static str, String)> {
    vec![
        ("modelIdentifier", model_identifier.to_string()),
        ("needsExecutionTool", bool_str(false)),
        ("canBeInstantiatedOnlyOncePerProcess", bool_str(false)),
        ("canGetAndSetFMUState", bool_str(can_get_and_set_fmu_state)),
        ("canSerializeFMUState", bool_str(can_serialize_fmu_state)),
        ("providesDirectionalDerivatives", bool_str(false)),
        ("providesAdjointDerivatives", bool_str(false)),
    ]
}
