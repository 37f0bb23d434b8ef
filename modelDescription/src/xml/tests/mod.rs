//! Tests of the FMI 2.0 writer and its checks: the fixtures and a typed
//! view of the XML for parsing it back here; the tests in [`output`] (what
//! is written, the GUID) and [`rules`] (the validation).

use std::collections::HashMap;

use super::guid::{Fnv128, FNV128_OFFSET};
use super::lexical::{is_structured_name, is_xs_date_time};
use super::table::default_initial;
use super::write::real_str;
use super::XmlError;
use crate::{
    BaseUnit, Causality, CoSimulation, DefaultExperiment, DisplayUnit, Fmu, Initial, LogCategory,
    ModelExchange, Unit, VarType, Variability, Variable,
};

use quick_xml::events::Event;
use quick_xml::Reader;
use serde::Deserialize;

const DATE: &str = "2024-02-29T23:59:58Z";

#[allow(clippy::too_many_arguments)]
pub(super) fn var(
    name: &'static str,
    value_reference: u32,
    ty: VarType,
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    start: Option<f64>,
    unit: &'static str,
) -> Variable {
    Variable {
        name,
        value_reference,
        ty,
        causality,
        variability,
        initial,
        start,
        unit,
        display_unit: "",
        description: "",
        min: None,
        max: None,
        derivative: None,
        event_indicator: false,
    }
}

/// A small interface covering every kind of variable the project uses.
pub(super) fn sample() -> Fmu {
    use Causality as C;
    use VarType as T;
    use Variability as V;
    let mut vars = vec![
        var(
            "time",
            0,
            T::Real,
            C::Independent,
            V::Continuous,
            None,
            None,
            "s",
        ),
        var(
            "m",
            1,
            T::Real,
            C::Parameter,
            V::Fixed,
            None,
            Some(1500.0),
            "kg",
        ),
        var(
            "k",
            2,
            T::Real,
            C::Parameter,
            V::Tunable,
            Some(Initial::Exact),
            Some(2.35e6),
            "N/m",
        ),
        var(
            "alpha",
            3,
            T::Real,
            C::Parameter,
            V::Fixed,
            None,
            Some(0.1),
            "deg",
        ),
        var(
            "mode",
            4,
            T::Integer,
            C::Parameter,
            V::Fixed,
            None,
            Some(1.0),
            "",
        ),
        var(
            "enable",
            5,
            T::Boolean,
            C::Parameter,
            V::Fixed,
            None,
            Some(1.0),
            "",
        ),
        var(
            "k_bar",
            6,
            T::Real,
            C::CalculatedParameter,
            V::Fixed,
            None,
            None,
            "N/m",
        ),
        var(
            "u",
            7,
            T::Real,
            C::Input,
            V::Continuous,
            None,
            Some(0.0),
            "m",
        ),
        var(
            "flag",
            8,
            T::Boolean,
            C::Input,
            V::Discrete,
            None,
            Some(0.0),
            "",
        ),
        var("x", 9, T::Real, C::Output, V::Continuous, None, None, "m"),
        var(
            "phi",
            10,
            T::Real,
            C::Output,
            V::Continuous,
            Some(Initial::Calculated),
            None,
            "rad",
        ),
        var(
            "count",
            11,
            T::Integer,
            C::Output,
            V::Discrete,
            Some(Initial::Exact),
            Some(-3.0),
            "",
        ),
        var(
            "x_guess",
            12,
            T::Real,
            C::Output,
            V::Continuous,
            Some(Initial::Approx),
            Some(1e-7),
            "m",
        ),
        var(
            "v_loc",
            13,
            T::Real,
            C::Local,
            V::Continuous,
            None,
            None,
            "m",
        ),
    ];
    vars[1].min = Some(0.0);
    vars[1].description = "body mass <sprung> & \"quoted\"";
    vars[4].min = Some(0.0);
    vars[4].max = Some(1.0);
    vars[10].display_unit = "deg";
    vars[10].description = "roll angle";
    Fmu {
        model_name: "Sample",
        description: "test interface",
        author: "FullCar team",
        version: "0.1.0",
        generation_tool: "model_description tests",
        model_exchange: None,
        co_simulation: CoSimulation {
            model_identifier: "Sample",
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: true,
            max_output_derivative_order: 1,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: false,
        },
        units: vec![
            Unit {
                name: "s",
                base: Some(BaseUnit::si(0, 0, 1, 0)),
                display_units: vec![],
            },
            Unit {
                name: "m",
                base: Some(BaseUnit::si(0, 1, 0, 0)),
                display_units: vec![DisplayUnit {
                    name: "mm",
                    factor: 1000.0,
                    offset: 0.0,
                }],
            },
            Unit {
                name: "kg",
                base: Some(BaseUnit::si(1, 0, 0, 0)),
                display_units: vec![],
            },
            Unit {
                name: "N/m",
                base: Some(BaseUnit::si(1, 0, -2, 0)),
                display_units: vec![],
            },
            Unit {
                name: "rad",
                base: Some(BaseUnit::si(0, 0, 0, 1)),
                display_units: vec![DisplayUnit {
                    name: "deg",
                    factor: 180.0 / std::f64::consts::PI,
                    offset: 0.0,
                }],
            },
            Unit {
                name: "deg",
                base: Some(BaseUnit {
                    rad: 1,
                    factor: std::f64::consts::PI / 180.0,
                    ..Default::default()
                }),
                display_units: vec![],
            },
            Unit {
                name: "m_above_ref",
                base: Some(BaseUnit {
                    m: 1,
                    offset: 0.5,
                    ..Default::default()
                }),
                display_units: vec![DisplayUnit {
                    name: "cm_above_ref",
                    factor: 100.0,
                    offset: -1.5,
                }],
            },
        ],
        log_categories: vec![
            LogCategory {
                name: "logStatusError",
                description: "errors",
            },
            LogCategory {
                name: "logAll",
                description: "",
            },
        ],
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 20.0,
            tolerance: 1e-6,
            step_size: 1e-3,
        },
        variables: vars,
    }
}

/// [`sample`] serving Model Exchange too: two states (`z`, and the output
/// `x`), their derivatives and two event indicators, as rows 15-19.
pub(super) fn sample_exchange() -> Fmu {
    use Causality as C;
    use VarType as T;
    use Variability as V;
    let mut fmu = sample();
    let local = |name, vr, initial, start, unit| {
        var(
            name,
            vr,
            T::Real,
            C::Local,
            V::Continuous,
            initial,
            start,
            unit,
        )
    };
    let z = local("z", 14, Some(Initial::Exact), Some(0.25), "m");
    let der_z = Variable {
        derivative: Some(15),
        ..local("der(z)", 15, None, None, "")
    };
    let der_x = Variable {
        derivative: Some(10),
        ..local("der(x)", 16, None, None, "")
    };
    let gap = Variable {
        event_indicator: true,
        ..local("gap", 17, None, None, "m")
    };
    let contact = Variable {
        event_indicator: true,
        description: "contact force sign",
        ..local("contact", 18, None, None, "")
    };
    fmu.variables.extend([z, der_z, der_x, gap, contact]);
    fmu.model_exchange = Some(ModelExchange {
        model_identifier: "Sample",
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: false,
        number_of_event_indicators: 2,
    });
    fmu
}

// --- typed view of the XML, for parsing it back ------------------------------

#[derive(Debug, Deserialize)]
struct Md {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@generationDateAndTime")]
    date: Option<String>,
    #[serde(rename = "@variableNamingConvention")]
    naming: String,
    #[serde(rename = "@numberOfEventIndicators")]
    event_indicators: String,
    #[serde(rename = "CoSimulation")]
    co_simulation: Cs,
    #[serde(rename = "UnitDefinitions")]
    units: UnitDefs,
    #[serde(rename = "LogCategories")]
    log_categories: LogCats,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: De,
    #[serde(rename = "ModelVariables")]
    model_variables: Mv,
    #[serde(rename = "ModelStructure")]
    model_structure: Ms,
}

#[derive(Debug, Deserialize)]
struct Cs {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: String,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: String,
    #[serde(rename = "@canInterpolateInputs")]
    interpolate: String,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_order: String,
    #[serde(rename = "@canRunAsynchronuously")]
    asynchronuously: String,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once: String,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory: String,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set: String,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize: String,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional: String,
}

#[derive(Debug, Deserialize)]
struct UnitDefs {
    #[serde(rename = "Unit")]
    units: Vec<UnitXml>,
}

#[derive(Debug, Deserialize)]
struct UnitXml {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "BaseUnit")]
    base: BaseXml,
    #[serde(rename = "DisplayUnit", default)]
    display: Vec<DisplayXml>,
}

#[derive(Debug, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
struct BaseXml {
    #[serde(rename = "@kg")]
    kg: Option<String>,
    #[serde(rename = "@m")]
    m: Option<String>,
    #[serde(rename = "@s")]
    s: Option<String>,
    #[serde(rename = "@rad")]
    rad: Option<String>,
    #[serde(rename = "@factor")]
    factor: Option<String>,
    #[serde(rename = "@offset")]
    offset: Option<String>,
}

#[derive(Debug, Deserialize)]
struct DisplayXml {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@factor")]
    factor: Option<String>,
    #[serde(rename = "@offset")]
    offset: Option<String>,
}

#[derive(Debug, Deserialize)]
struct LogCats {
    #[serde(rename = "Category")]
    categories: Vec<CatXml>,
}

#[derive(Debug, Deserialize)]
struct CatXml {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@description")]
    description: Option<String>,
}

#[derive(Debug, Deserialize)]
struct De {
    #[serde(rename = "@startTime")]
    start: String,
    #[serde(rename = "@stopTime")]
    stop: String,
    #[serde(rename = "@tolerance")]
    tolerance: String,
    #[serde(rename = "@stepSize")]
    step: String,
}

#[derive(Debug, Deserialize)]
struct Mv {
    #[serde(rename = "ScalarVariable")]
    vars: Vec<SvXml>,
}

#[derive(Debug, Deserialize)]
struct SvXml {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    vr: String,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@causality")]
    causality: String,
    #[serde(rename = "@variability")]
    variability: String,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "Real")]
    real: Option<TypeXml>,
    #[serde(rename = "Integer")]
    integer: Option<TypeXml>,
    #[serde(rename = "Boolean")]
    boolean: Option<TypeXml>,
}

#[derive(Debug, Deserialize, Default, PartialEq)]
#[serde(deny_unknown_fields)]
struct TypeXml {
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@unit")]
    unit: Option<String>,
    #[serde(rename = "@displayUnit")]
    display_unit: Option<String>,
    #[serde(rename = "@min")]
    min: Option<String>,
    #[serde(rename = "@max")]
    max: Option<String>,
}

#[derive(Debug, Deserialize)]
struct Ms {
    #[serde(rename = "Outputs")]
    outputs: Option<Unknowns>,
    #[serde(rename = "Derivatives")]
    derivatives: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Option<Unknowns>,
}

#[derive(Debug, Deserialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<UnknownXml>,
}

#[derive(Debug, Deserialize)]
struct UnknownXml {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies")]
    dependencies: Option<String>,
}

fn parse(xml: &str) -> Md {
    quick_xml::de::from_str(xml).expect("XML parses back into the typed view")
}

fn s(x: &str) -> Option<String> {
    Some(x.to_string())
}

// the tests, by topic
mod output;
mod rules;
