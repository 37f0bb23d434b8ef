//! [`Fmu::to_xml`]: the FMI 2.0 modelDescription.xml text, written with
//! quick-xml, and the pieces an FMI 3.0 writer shares with it (the document
//! frame, the optional root attributes, units, log categories, the default
//! experiment), which both versions spell alike.

use std::io;

use quick_xml::events::{BytesDecl, BytesText, Event};
use quick_xml::writer::ElementWriter;
use quick_xml::Writer;

use super::lexical::{is_xs_date_time, naming_convention};
use super::XmlError;
use crate::{DefaultExperiment, Fmu, LogCategory, Unit, VarType};

impl Fmu {
    /// The complete FMI 2.0 modelDescription.xml of this interface (with a
    /// ModelExchange element when it has one), after [`Fmu::validate`].
    ///
    /// `generation_date_and_time` must be an xs:dateTime such as
    /// `2024-01-31T12:00:00Z`; an empty string omits the (optional)
    /// attribute, which makes the output reproducible.
    pub fn to_xml(&self, generation_date_and_time: &str) -> Result<String, XmlError> {
        self.validate()?;
        document(generation_date_and_time, |w| {
            self.write_root(w, generation_date_and_time)
        })
    }

    fn write_root(&self, w: &mut Writer<Vec<u8>>, date: &str) -> io::Result<()> {
        let guid = self.guid();
        let mut attrs: Vec<(&str, String)> = vec![
            ("fmiVersion", "2.0".into()),
            ("modelName", self.model_name.into()),
            ("guid", guid),
        ];
        attrs.extend(self.optional_root_attributes(date));
        let indicators = self
            .model_exchange
            .as_ref()
            .map_or(0, |me| me.number_of_event_indicators);
        attrs.push(("numberOfEventIndicators", indicators.to_string()));

        element(w, "fmiModelDescription", &attrs, true).write_inner_content(|w| {
            // the schema wants ModelExchange before CoSimulation
            if let Some(me) = &self.model_exchange {
                let me_attrs: Vec<(&str, String)> = vec![
                    ("modelIdentifier", me.model_identifier.into()),
                    ("needsExecutionTool", bool_str(false)),
                    ("completedIntegratorStepNotNeeded", bool_str(false)),
                    ("canBeInstantiatedOnlyOncePerProcess", bool_str(false)),
                    ("canNotUseMemoryManagementFunctions", bool_str(true)),
                    (
                        "canGetAndSetFMUstate",
                        bool_str(me.can_get_and_set_fmu_state),
                    ),
                    ("canSerializeFMUstate", bool_str(me.can_serialize_fmu_state)),
                    ("providesDirectionalDerivative", bool_str(false)),
                ];
                element(w, "ModelExchange", &me_attrs, true).write_empty()?;
            }
            let cs = &self.co_simulation;
            let cs_attrs: Vec<(&str, String)> = vec![
                ("modelIdentifier", cs.model_identifier.into()),
                ("needsExecutionTool", bool_str(false)),
                (
                    "canHandleVariableCommunicationStepSize",
                    bool_str(cs.can_handle_variable_communication_step_size),
                ),
                ("canInterpolateInputs", bool_str(cs.can_interpolate_inputs)),
                (
                    "maxOutputDerivativeOrder",
                    cs.max_output_derivative_order.to_string(),
                ),
                ("canRunAsynchronuously", bool_str(false)),
                ("canBeInstantiatedOnlyOncePerProcess", bool_str(false)),
                ("canNotUseMemoryManagementFunctions", bool_str(true)),
                (
                    "canGetAndSetFMUstate",
                    bool_str(cs.can_get_and_set_fmu_state),
                ),
                ("canSerializeFMUstate", bool_str(cs.can_serialize_fmu_state)),
                ("providesDirectionalDerivative", bool_str(false)),
            ];
            element(w, "CoSimulation", &cs_attrs, true).write_empty()?;

            write_units(w, &self.units)?;
            write_log_categories(w, &self.log_categories)?;
            write_default_experiment(w, &self.default_experiment)?;
            w.create_element("ModelVariables")
                .write_inner_content(|w| self.write_variables(w))?;
            let outputs = self.output_indices();
            let derivatives = self.derivative_indices();
            let initial_unknowns = self.initial_unknown_indices();
            if outputs.is_empty() && derivatives.is_empty() && initial_unknowns.is_empty() {
                w.create_element("ModelStructure").write_empty()?;
            } else {
                w.create_element("ModelStructure")
                    .write_inner_content(|w| {
                        write_unknowns(w, "Outputs", &outputs)?;
                        write_unknowns(w, "Derivatives", &derivatives)?;
                        write_unknowns(w, "InitialUnknowns", &initial_unknowns)
                    })?;
            }
            Ok(())
        })?;
        Ok(())
    }

    fn write_variables(&self, w: &mut Writer<Vec<u8>>) -> io::Result<()> {
        for (i, v) in self.variables.iter().enumerate() {
            w.write_event(Event::Comment(BytesText::from_escaped(format!(
                " index {} ",
                i + 1
            ))))?;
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
            element(w, "ScalarVariable", &a, false).write_inner_content(|w| {
                let mut t: Vec<(&str, String)> = Vec::new();
                match v.ty {
                    VarType::Real => {
                        if !v.unit.is_empty() {
                            t.push(("unit", v.unit.into()));
                        }
                        if !v.display_unit.is_empty() {
                            t.push(("displayUnit", v.display_unit.into()));
                        }
                        t.extend(v.min.map(|x| ("min", real_str(x))));
                        t.extend(v.max.map(|x| ("max", real_str(x))));
                        t.extend(v.start.map(|x| ("start", real_str(x))));
                        t.extend(v.derivative.map(|i| ("derivative", i.to_string())));
                    }
                    VarType::Integer => {
                        t.extend(v.min.map(|x| ("min", int_str(x))));
                        t.extend(v.max.map(|x| ("max", int_str(x))));
                        t.extend(v.start.map(|x| ("start", int_str(x))));
                    }
                    VarType::Boolean => {
                        t.extend(v.start.map(|x| ("start", bool_str(x != 0.0))));
                    }
                }
                element(w, v.ty.as_str(), &t, false).write_empty()?;
                Ok(())
            })?;
        }
        Ok(())
    }

    /// description, author, version, generationTool and
    /// generationDateAndTime where not empty, then variableNamingConvention:
    /// the root attributes after the version and the identity, the same in
    /// FMI 2.0 and 3.0.
    pub(super) fn optional_root_attributes(&self, date: &str) -> Vec<(&'static str, String)> {
        let optional = [
            ("description", self.description),
            ("author", self.author),
            ("version", self.version),
            ("generationTool", self.generation_tool),
            ("generationDateAndTime", date),
        ];
        let mut attrs: Vec<(&'static str, String)> = optional
            .into_iter()
            .filter(|(_, v)| !v.is_empty())
            .map(|(k, v)| (k, v.to_string()))
            .collect();
        attrs.push(("variableNamingConvention", naming_convention(self).into()));
        attrs
    }
}

/// The whole file: the XML declaration, what `root` writes, a final
/// newline; after checking that `date` is empty or an xs:dateTime.
pub(super) fn document(
    date: &str,
    root: impl FnOnce(&mut Writer<Vec<u8>>) -> io::Result<()>,
) -> Result<String, XmlError> {
    if !date.is_empty() && !is_xs_date_time(date) {
        return Err(XmlError::InvalidDateTime {
            value: date.to_string(),
        });
    }
    let mut w = Writer::new_with_indent(Vec::with_capacity(64 * 1024), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    root(&mut w)?;
    let mut bytes = w.into_inner();
    bytes.push(b'\n');
    String::from_utf8(bytes).map_err(|e| XmlError::Write(e.to_string()))
}

/// UnitDefinitions (omitted when there are no units). A unit without a
/// base unit (non-integer exponents) has no BaseUnit element.
pub(super) fn write_units(w: &mut Writer<Vec<u8>>, units: &[Unit]) -> io::Result<()> {
    if units.is_empty() {
        return Ok(());
    }
    w.create_element("UnitDefinitions")
        .write_inner_content(|w| {
            for u in units {
                element(w, "Unit", &[("name", u.name.to_string())], false).write_inner_content(
                    |w| {
                        if let Some(b) = &u.base {
                            let mut a: Vec<(&str, String)> =
                                [("kg", b.kg), ("m", b.m), ("s", b.s), ("rad", b.rad)]
                                    .into_iter()
                                    .filter(|(_, e)| *e != 0)
                                    .map(|(k, e)| (k, e.to_string()))
                                    .collect();
                            if b.factor != 1.0 {
                                a.push(("factor", real_str(b.factor)));
                            }
                            if b.offset != 0.0 {
                                a.push(("offset", real_str(b.offset)));
                            }
                            element(w, "BaseUnit", &a, false).write_empty()?;
                        }
                        for d in &u.display_units {
                            let mut a = vec![("name", d.name.to_string())];
                            if d.factor != 1.0 {
                                a.push(("factor", real_str(d.factor)));
                            }
                            if d.offset != 0.0 {
                                a.push(("offset", real_str(d.offset)));
                            }
                            element(w, "DisplayUnit", &a, false).write_empty()?;
                        }
                        Ok(())
                    },
                )?;
            }
            Ok(())
        })?;
    Ok(())
}

/// LogCategories (omitted when there are none).
pub(super) fn write_log_categories(
    w: &mut Writer<Vec<u8>>,
    categories: &[LogCategory],
) -> io::Result<()> {
    if categories.is_empty() {
        return Ok(());
    }
    w.create_element("LogCategories").write_inner_content(|w| {
        for c in categories {
            let mut a = vec![("name", c.name.to_string())];
            if !c.description.is_empty() {
                a.push(("description", c.description.to_string()));
            }
            element(w, "Category", &a, false).write_empty()?;
        }
        Ok(())
    })?;
    Ok(())
}

pub(super) fn write_default_experiment(
    w: &mut Writer<Vec<u8>>,
    de: &DefaultExperiment,
) -> io::Result<()> {
    element(
        w,
        "DefaultExperiment",
        &[
            ("startTime", real_str(de.start_time)),
            ("stopTime", real_str(de.stop_time)),
            ("tolerance", real_str(de.tolerance)),
            ("stepSize", real_str(de.step_size)),
        ],
        false,
    )
    .write_empty()?;
    Ok(())
}

/// One list of the ModelStructure (omitted when empty: the XSD wants at
/// least one Unknown in it).
fn write_unknowns(w: &mut Writer<Vec<u8>>, list: &str, indices: &[usize]) -> io::Result<()> {
    if indices.is_empty() {
        return Ok(());
    }
    w.create_element(list).write_inner_content(|w| {
        for i in indices {
            element(w, "Unknown", &[("index", i.to_string())], false).write_empty()?;
        }
        Ok(())
    })?;
    Ok(())
}

/// A start tag with `attrs` (values are escaped by quick-xml); with
/// `multiline` every attribute goes on its own line.
pub(super) fn element<'w>(
    w: &'w mut Writer<Vec<u8>>,
    name: &'w str,
    attrs: &'w [(&'w str, String)],
    multiline: bool,
) -> ElementWriter<'w, Vec<u8>> {
    let mut e = w.create_element(name);
    for (k, v) in attrs {
        if multiline {
            e = e.new_line();
        }
        e = e.with_attribute((*k, v.as_str()));
    }
    e
}

pub(super) fn bool_str(b: bool) -> String {
    if b { "true" } else { "false" }.to_string()
}

/// An xs:double that parses back to exactly `x`: Rust's shortest
/// round-trip representation (`{:?}`: `1500.0`, `0.08`, `1e-6`, `2.35e6`),
/// with the XSD spellings of the special values.
pub(crate) fn real_str(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{x:?}")
    }
}

/// An integral value (checked by validation) without a decimal point.
pub(super) fn int_str(x: f64) -> String {
    (x as i64).to_string()
}
