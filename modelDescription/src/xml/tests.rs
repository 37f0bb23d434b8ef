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

// --- tests -------------------------------------------------------------------

#[test]
fn sample_is_valid() {
    sample().validate().unwrap();
}

#[test]
fn xml_is_well_formed() {
    let xml = sample().to_xml(DATE).unwrap();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription"));
    let mut reader = Reader::from_str(&xml);
    reader.config_mut().check_end_names = true;
    let (mut depth, mut elements, mut scalar_variables) = (0i32, 0usize, 0usize);
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Eof => break,
            Event::Start(e) => {
                depth += 1;
                elements += 1;
                if e.name().0 == "ScalarVariable" {
                    scalar_variables += 1;
                }
                for a in e.attributes() {
                    a.expect("well-formed attribute")
                        .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                        .expect("attribute unescapes");
                }
            }
            Event::Empty(e) => {
                elements += 1;
                for a in e.attributes() {
                    a.expect("well-formed attribute")
                        .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                        .expect("attribute unescapes");
                }
            }
            Event::End(_) => depth -= 1,
            _ => {}
        }
        assert!(depth >= 0);
    }
    assert_eq!(depth, 0);
    assert_eq!(scalar_variables, 14);
    assert!(elements > 40);
}

#[test]
fn root_and_co_simulation_attributes() {
    let fmu = sample();
    let md = parse(&fmu.to_xml(DATE).unwrap());
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "Sample");
    assert_eq!(md.guid, fmu.guid());
    assert_eq!(md.date.as_deref(), Some(DATE));
    assert_eq!(md.naming, "structured");
    assert_eq!(md.event_indicators, "0");
    let cs = &md.co_simulation;
    assert_eq!(cs.model_identifier, "Sample");
    assert_eq!(cs.needs_execution_tool, "false");
    assert_eq!(cs.variable_step, "true");
    assert_eq!(cs.interpolate, "true");
    assert_eq!(cs.max_order, "1");
    assert_eq!(cs.asynchronuously, "false");
    assert_eq!(cs.once, "false");
    assert_eq!(cs.no_memory, "true");
    assert_eq!(cs.get_set, "true");
    assert_eq!(cs.serialize, "false");
    assert_eq!(cs.directional, "false");
    let de = &md.default_experiment;
    assert_eq!(
        (&*de.start, &*de.stop, &*de.tolerance, &*de.step),
        ("0.0", "20.0", "1e-6", "0.001")
    );
    let cats: Vec<_> = md
        .log_categories
        .categories
        .iter()
        .map(|c| (c.name.as_str(), c.description.as_deref()))
        .collect();
    assert_eq!(cats, [("logStatusError", Some("errors")), ("logAll", None)]);
}

#[test]
fn empty_date_omits_attribute_and_naming_falls_back_to_flat() {
    let mut fmu = sample();
    let xml = fmu.to_xml("").unwrap();
    assert!(!xml.contains("generationDateAndTime"));
    assert_eq!(parse(&xml).date, None);
    fmu.variables[13].name = "v loc";
    assert_eq!(parse(&fmu.to_xml("").unwrap()).naming, "flat");
}

#[test]
fn unit_definitions() {
    let md = parse(&sample().to_xml(DATE).unwrap());
    let find = |n: &str| md.units.units.iter().find(|u| u.name == n).unwrap();
    assert_eq!(md.units.units.len(), 7);
    assert_eq!(
        find("m").base,
        BaseXml {
            m: s("1"),
            ..Default::default()
        }
    );
    assert_eq!(
        find("N/m").base,
        BaseXml {
            kg: s("1"),
            s: s("-2"),
            ..Default::default()
        }
    );
    assert_eq!(
        find("deg").base,
        BaseXml {
            rad: s("1"),
            factor: s("0.017453292519943295"),
            ..Default::default()
        }
    );
    assert_eq!(
        find("m_above_ref").base,
        BaseXml {
            m: s("1"),
            offset: s("0.5"),
            ..Default::default()
        }
    );
    let rad = find("rad");
    assert_eq!(rad.display.len(), 1);
    assert_eq!(rad.display[0].name, "deg");
    assert_eq!(rad.display[0].factor.as_deref(), Some("57.29577951308232"));
    assert_eq!(rad.display[0].offset, None);
    let cm = &find("m_above_ref").display[0];
    assert_eq!(
        (cm.factor.as_deref(), cm.offset.as_deref()),
        (Some("100.0"), Some("-1.5"))
    );
    assert!(find("kg").display.is_empty());
}

#[test]
fn model_variables() {
    let fmu = sample();
    let md = parse(&fmu.to_xml(DATE).unwrap());
    let vars = &md.model_variables.vars;
    assert_eq!(vars.len(), fmu.variables.len());
    for (x, v) in vars.iter().zip(&fmu.variables) {
        assert_eq!(x.name, v.name);
        assert_eq!(x.vr, v.value_reference.to_string());
        assert_eq!(x.causality, v.causality.as_str());
        assert_eq!(x.variability, v.variability.as_str());
        assert_eq!(x.initial.as_deref(), v.initial.map(Initial::as_str));
        let present = [&x.real, &x.integer, &x.boolean]
            .iter()
            .filter(|t| t.is_some())
            .count();
        assert_eq!(present, 1, "{}: exactly one type element", v.name);
    }
    let ty = |name: &str| {
        let x = vars.iter().find(|x| x.name == name).unwrap();
        x.real
            .as_ref()
            .or(x.integer.as_ref())
            .or(x.boolean.as_ref())
            .unwrap()
    };
    let m = vars.iter().find(|x| x.name == "m").unwrap();
    assert_eq!(
        m.description.as_deref(),
        Some("body mass <sprung> & \"quoted\"")
    );
    assert_eq!(
        *m.real.as_ref().unwrap(),
        TypeXml {
            start: s("1500.0"),
            unit: s("kg"),
            min: s("0.0"),
            ..Default::default()
        }
    );
    assert_eq!(
        *ty("time"),
        TypeXml {
            unit: s("s"),
            ..Default::default()
        }
    );
    assert_eq!(ty("k").start.as_deref(), Some("2350000.0"));
    assert_eq!(ty("alpha").start.as_deref(), Some("0.1"));
    assert_eq!(
        *vars
            .iter()
            .find(|x| x.name == "mode")
            .unwrap()
            .integer
            .as_ref()
            .unwrap(),
        TypeXml {
            start: s("1"),
            min: s("0"),
            max: s("1"),
            ..Default::default()
        }
    );
    assert_eq!(
        vars.iter().find(|x| x.name == "enable").unwrap().boolean,
        Some(TypeXml {
            start: s("true"),
            ..Default::default()
        })
    );
    assert_eq!(ty("flag").start.as_deref(), Some("false"));
    assert_eq!(ty("k_bar").start, None);
    assert_eq!(ty("x").start, None);
    assert_eq!(ty("count").start.as_deref(), Some("-3"));
    assert_eq!(ty("x_guess").start.as_deref(), Some("1e-7"));
    assert_eq!(
        *ty("phi"),
        TypeXml {
            unit: s("rad"),
            display_unit: s("deg"),
            ..Default::default()
        }
    );
}

#[test]
fn model_structure_indices() {
    let fmu = sample();
    let md = parse(&fmu.to_xml(DATE).unwrap());
    let ms = &md.model_structure;
    let idx = |u: &Option<Unknowns>| -> Vec<usize> {
        u.as_ref()
            .unwrap()
            .unknowns
            .iter()
            .map(|u| {
                assert_eq!(u.dependencies, None);
                u.index
            })
            .collect()
    };
    // x, phi, count, x_guess.
    assert_eq!(idx(&ms.outputs), [10, 11, 12, 13]);
    // k_bar (calculatedParameter), x (default calculated), phi (calculated),
    // x_guess (approx); not count (exact).
    assert_eq!(idx(&ms.initial_unknowns), [7, 10, 11, 13]);
    assert!(ms.derivatives.is_none());
    assert_eq!(fmu.output_indices(), [10, 11, 12, 13]);
    assert_eq!(fmu.initial_unknown_indices(), [7, 10, 11, 13]);
    for i in idx(&ms.outputs) {
        assert_eq!(
            md.model_variables.vars[i - 1].causality,
            "output",
            "index {i} is 1-based"
        );
    }
}

#[test]
fn no_outputs_no_empty_lists() {
    let mut fmu = sample();
    fmu.variables.retain(|v| {
        !matches!(
            v.causality,
            Causality::Output | Causality::CalculatedParameter
        )
    });
    fmu.units.clear();
    fmu.variables.iter_mut().for_each(|v| {
        v.unit = "";
        v.display_unit = "";
    });
    fmu.log_categories.clear();
    let xml = fmu.to_xml("").unwrap();
    for tag in [
        "<Outputs",
        "<InitialUnknowns",
        "<UnitDefinitions",
        "<LogCategories",
    ] {
        assert!(!xml.contains(tag), "{tag} must be omitted when empty");
    }
    assert!(xml.contains("<ModelStructure/>") || xml.contains("<ModelStructure></ModelStructure>"));
}

#[test]
fn reals_round_trip_as_xs_double() {
    let values = [
        0.0,
        -0.0,
        1.0,
        0.1,
        1e-6,
        1e-7,
        2.35e6,
        1e16,
        1e17,
        1.5e300,
        5e-324,
        f64::MAX,
        f64::MIN_POSITIVE,
        std::f64::consts::PI / 180.0,
        -123.456,
        9.67,
    ];
    for x in values {
        let t = real_str(x);
        assert!(is_xs_double(&t), "{t} is an xs:double");
        let back: f64 = t.parse().unwrap();
        assert_eq!(back.to_bits(), x.to_bits(), "{t}");
    }
    assert_eq!(real_str(f64::INFINITY), "INF");
    assert_eq!(real_str(f64::NEG_INFINITY), "-INF");
    assert_eq!(real_str(f64::NAN), "NaN");
}

/// The xs:double lexical space (without the special values).
fn is_xs_double(t: &str) -> bool {
    let t = t.strip_prefix(['+', '-']).unwrap_or(t);
    let (mantissa, exponent) = match t.find(['e', 'E']) {
        Some(i) => (&t[..i], Some(&t[i + 1..])),
        None => (t, None),
    };
    let digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
    let mantissa_ok = match mantissa.split_once('.') {
        Some((a, b)) => (!a.is_empty() || !b.is_empty()) && digits(a) && digits(b),
        None => !mantissa.is_empty() && digits(mantissa),
    };
    let exponent_ok = exponent.is_none_or(|e| {
        let e = e.strip_prefix(['+', '-']).unwrap_or(e);
        !e.is_empty() && digits(e)
    });
    mantissa_ok && exponent_ok
}

#[test]
fn guid_is_stable() {
    let fmu = sample();
    let g = fmu.guid();
    assert_eq!(g, "{8f606e2b-fb62-8337-9d8f-40ec767596df}");
    assert_eq!(fmu.clone().guid(), g);
    // Format: braces, 8-4-4-4-12 lower-case hex, UUIDv8 version and variant.
    let inner = g.strip_prefix('{').unwrap().strip_suffix('}').unwrap();
    let groups: Vec<_> = inner.split('-').map(str::len).collect();
    assert_eq!(groups, [8, 4, 4, 4, 12]);
    assert!(inner
        .chars()
        .all(|c| c == '-' || c.is_ascii_digit() || ('a'..='f').contains(&c)));
    assert_eq!(&inner[14..15], "8");
    assert!("89ab".contains(&inner[19..20]));
    // The date is not part of the interface.
    assert_eq!(parse(&fmu.to_xml("").unwrap()).guid, g);
    assert_eq!(parse(&fmu.to_xml(DATE).unwrap()).guid, g);
}

#[test]
fn guid_changes_on_every_kind_of_edit() {
    type Edit = fn(&mut Fmu);
    let edits: &[(&str, Edit)] = &[
        ("model name", |f| f.model_name = "Sample2"),
        ("description", |f| f.description = "other"),
        ("author", |f| f.author = "someone"),
        ("version", |f| f.version = "0.1.1"),
        ("generation tool", |f| f.generation_tool = "x"),
        ("model identifier", |f| {
            f.co_simulation.model_identifier = "S"
        }),
        ("variable step flag", |f| {
            f.co_simulation.can_handle_variable_communication_step_size = false
        }),
        ("interpolate flag", |f| {
            f.co_simulation.can_interpolate_inputs = false
        }),
        ("derivative order", |f| {
            f.co_simulation.max_output_derivative_order = 2
        }),
        ("get/set flag", |f| {
            f.co_simulation.can_get_and_set_fmu_state = false
        }),
        ("serialize flag", |f| {
            f.co_simulation.can_serialize_fmu_state = true
        }),
        ("unit name", |f| f.units[2].name = "kilogram"),
        ("unit exponent", |f| {
            f.units[3].base.as_mut().unwrap().s = -1
        }),
        ("unit factor", |f| {
            f.units[5].base.as_mut().unwrap().factor = 0.0175
        }),
        ("unit offset", |f| {
            f.units[6].base.as_mut().unwrap().offset = 0.25
        }),
        ("display unit factor", |f| {
            f.units[4].display_units[0].factor = 57.3
        }),
        ("display unit added", |f| {
            f.units[0].display_units.push(DisplayUnit {
                name: "ms",
                factor: 1000.0,
                offset: 0.0,
            })
        }),
        ("unit removed", |f| {
            f.units.pop();
        }),
        ("log category", |f| f.log_categories[1].description = "all"),
        ("stop time", |f| f.default_experiment.stop_time = 21.0),
        ("tolerance", |f| f.default_experiment.tolerance = 1e-7),
        ("step size", |f| f.default_experiment.step_size = 2e-3),
        ("start time", |f| f.default_experiment.start_time = -1.0),
        ("variable name", |f| f.variables[3].name = "beta"),
        ("value reference", |f| f.variables[3].value_reference = 99),
        ("type", |f| f.variables[5].ty = VarType::Integer),
        ("causality", |f| {
            f.variables[13].causality = Causality::Output
        }),
        ("variability", |f| {
            f.variables[1].variability = Variability::Tunable
        }),
        ("initial", |f| f.variables[1].initial = Some(Initial::Exact)),
        ("start", |f| f.variables[1].start = Some(1501.0)),
        ("start -0", |f| f.variables[7].start = Some(-0.0)),
        ("start removed", |f| f.variables[1].start = None),
        ("unit", |f| f.variables[9].unit = "mm"),
        ("display unit", |f| f.variables[9].display_unit = "mm"),
        ("variable description", |f| f.variables[9].description = "x"),
        ("min", |f| f.variables[1].min = Some(1.0)),
        ("max", |f| f.variables[1].max = Some(1e4)),
        ("order", |f| f.variables.swap(8, 9)),
        ("variable removed", |f| {
            f.variables.pop();
        }),
        ("variable added", |f| {
            let mut v = f.variables[13].clone();
            v.name = "w_loc";
            v.value_reference = 14;
            f.variables.push(v);
        }),
        // Moving text between adjacent fields must change it too.
        ("field boundary", |f| {
            f.description = "test interfaceFullCar team";
            f.author = "";
        }),
    ];
    let base = sample().guid();
    let mut seen = HashMap::new();
    seen.insert(base.clone(), "sample");
    for (what, edit) in edits {
        let mut fmu = sample();
        edit(&mut fmu);
        let g = fmu.guid();
        if let Some(prev) = seen.insert(g.clone(), what) {
            panic!("edit `{what}` gives the same GUID as `{prev}`: {g}");
        }
    }
}

#[test]
fn guid_is_cheap() {
    let fmu = sample();
    let t = std::time::Instant::now();
    for _ in 0..1000 {
        std::hint::black_box(fmu.guid());
    }
    // Generous even for an unoptimised build on a loaded machine.
    assert!(t.elapsed() < std::time::Duration::from_secs(2));
}

#[test]
fn default_initials_follow_the_table() {
    use Causality as C;
    use Variability as V;
    let cases = [
        (C::Parameter, V::Fixed, Some(Initial::Exact)),
        (C::Parameter, V::Tunable, Some(Initial::Exact)),
        (C::CalculatedParameter, V::Fixed, Some(Initial::Calculated)),
        (C::Local, V::Tunable, Some(Initial::Calculated)),
        (C::Output, V::Constant, Some(Initial::Exact)),
        (C::Local, V::Constant, Some(Initial::Exact)),
        (C::Output, V::Continuous, Some(Initial::Calculated)),
        (C::Output, V::Discrete, Some(Initial::Calculated)),
        (C::Local, V::Continuous, Some(Initial::Calculated)),
        (C::Input, V::Continuous, None),
        (C::Input, V::Discrete, None),
        (C::Independent, V::Continuous, None),
        // Illegal pairs have no default.
        (C::Parameter, V::Continuous, None),
        (C::Input, V::Fixed, None),
    ];
    for (c, v, expected) in cases {
        assert_eq!(default_initial(c, v), expected, "{c:?} {v:?}");
    }
    let fmu = sample();
    assert_eq!(
        fmu.variable("x").unwrap().effective_initial(),
        Some(Initial::Calculated)
    );
    assert_eq!(fmu.variable("u").unwrap().effective_initial(), None);
    assert!(fmu.variable("nope").is_none());
}

#[test]
fn every_legal_triple_is_accepted_and_every_illegal_one_refused() {
    use Causality as C;
    use Variability as V;
    let causalities = [
        C::Parameter,
        C::CalculatedParameter,
        C::Input,
        C::Output,
        C::Local,
        C::Independent,
    ];
    let variabilities = [
        V::Constant,
        V::Fixed,
        V::Tunable,
        V::Discrete,
        V::Continuous,
    ];
    let initials = [
        None,
        Some(Initial::Exact),
        Some(Initial::Approx),
        Some(Initial::Calculated),
    ];
    // The FMI 2.0 table (section 2.2.7), written out independently.
    let legal = |c: C, v: V, i: Option<Initial>| -> bool {
        use Initial as I;
        match (c, v) {
            (C::Parameter, V::Fixed | V::Tunable) => matches!(i, None | Some(I::Exact)),
            (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => {
                matches!(i, None | Some(I::Approx | I::Calculated))
            }
            (C::Output | C::Local, V::Constant) => matches!(i, None | Some(I::Exact)),
            (C::Output | C::Local, V::Discrete | V::Continuous) => true,
            (C::Input, V::Discrete | V::Continuous) => i.is_none(),
            (C::Independent, V::Continuous) => i.is_none(),
            _ => false,
        }
    };
    let mut n_legal = 0;
    for c in causalities {
        for v in variabilities {
            for i in initials {
                let mut fmu = sample();
                let start = match (c, i.or(default_initial(c, v))) {
                    (C::Input, _) | (_, Some(Initial::Exact | Initial::Approx)) => Some(0.0),
                    _ => None,
                };
                if c == C::Independent {
                    fmu.variables.remove(0);
                }
                fmu.variables
                    .push(var("probe", 100, VarType::Real, c, v, i, start, ""));
                let r = fmu.validate();
                if legal(c, v, i) {
                    n_legal += 1;
                    r.unwrap_or_else(|e| panic!("{c:?} {v:?} {i:?} refused: {e}"));
                } else {
                    assert!(
                        matches!(r, Err(XmlError::IllegalCombination { ref variable, .. }) if variable == "probe"),
                        "{c:?} {v:?} {i:?} accepted: {r:?}"
                    );
                }
            }
        }
    }
    assert_eq!(n_legal, 2 * 2 + 2 * 2 * 3 + 2 * 2 + 2 * 2 * 4 + 2 + 1);
}

#[test]
fn each_validation_error_fires() {
    type Edit = fn(&mut Fmu);
    type Check = fn(&XmlError) -> bool;
    let cases: &[(&str, Edit, Check)] = &[
        (
            "empty variable name",
            |f| f.variables[3].name = "",
            |e| matches!(e, XmlError::InvalidName { variable, .. } if variable == "(value reference 3)"),
        ),
        (
            "padded name",
            |f| f.variables[3].name = " alpha",
            |e| matches!(e, XmlError::InvalidName { variable, .. } if variable == " alpha"),
        ),
        (
            "control character in description",
            |f| f.variables[3].description = "line\nbreak",
            |e| matches!(e, XmlError::InvalidText { field, .. } if field.contains("alpha")),
        ),
        (
            "duplicate name",
            |f| f.variables[13].name = "x",
            |e| matches!(e, XmlError::DuplicateName { variable } if variable == "x"),
        ),
        (
            "duplicate value reference",
            |f| f.variables[13].value_reference = 9,
            |e| matches!(e, XmlError::DuplicateValueReference { variable, other, value_reference: 9 } if variable == "v_loc" && other == "x"),
        ),
        (
            "continuous Integer",
            |f| f.variables[11].variability = Variability::Continuous,
            |e| matches!(e, XmlError::ContinuousNonReal { variable, ty: VarType::Integer } if variable == "count"),
        ),
        (
            "continuous Boolean input",
            |f| f.variables[8].variability = Variability::Continuous,
            |e| matches!(e, XmlError::ContinuousNonReal { variable, ty: VarType::Boolean } if variable == "flag"),
        ),
        (
            "continuous parameter",
            |f| f.variables[1].variability = Variability::Continuous,
            |e| matches!(e, XmlError::IllegalCombination { variable, .. } if variable == "m"),
        ),
        (
            "parameter approx",
            |f| f.variables[1].initial = Some(Initial::Approx),
            |e| matches!(e, XmlError::IllegalCombination { variable, initial: Some(Initial::Approx), .. } if variable == "m"),
        ),
        (
            "input with initial",
            |f| f.variables[7].initial = Some(Initial::Exact),
            |e| matches!(e, XmlError::IllegalCombination { variable, .. } if variable == "u"),
        ),
        (
            "calculatedParameter exact",
            |f| {
                f.variables[6].initial = Some(Initial::Exact);
                f.variables[6].start = Some(1.0);
            },
            |e| matches!(e, XmlError::IllegalCombination { variable, .. } if variable == "k_bar"),
        ),
        (
            "Integer independent",
            |f| f.variables[0].ty = VarType::Integer,
            |e| matches!(e, XmlError::ContinuousNonReal { variable, .. } if variable == "time"),
        ),
        (
            "parameter without start",
            |f| f.variables[1].start = None,
            |e| matches!(e, XmlError::MissingStart { variable } if variable == "m"),
        ),
        (
            "input without start",
            |f| f.variables[7].start = None,
            |e| matches!(e, XmlError::MissingStart { variable } if variable == "u"),
        ),
        (
            "approx output without start",
            |f| f.variables[12].start = None,
            |e| matches!(e, XmlError::MissingStart { variable } if variable == "x_guess"),
        ),
        (
            "exact output without start",
            |f| f.variables[11].start = None,
            |e| matches!(e, XmlError::MissingStart { variable } if variable == "count"),
        ),
        (
            "output (default calculated) with start",
            |f| f.variables[9].start = Some(0.0),
            |e| matches!(e, XmlError::ForbiddenStart { variable } if variable == "x"),
        ),
        (
            "calculatedParameter with start",
            |f| f.variables[6].start = Some(1.0),
            |e| matches!(e, XmlError::ForbiddenStart { variable } if variable == "k_bar"),
        ),
        (
            "independent with start",
            |f| f.variables[0].start = Some(0.0),
            |e| matches!(e, XmlError::ForbiddenStart { variable } if variable == "time"),
        ),
        (
            "NaN start",
            |f| f.variables[2].start = Some(f64::NAN),
            |e| matches!(e, XmlError::InvalidStart { variable, .. } if variable == "k"),
        ),
        (
            "fractional Integer start",
            |f| f.variables[4].start = Some(0.5),
            |e| matches!(e, XmlError::InvalidStart { variable, .. } if variable == "mode"),
        ),
        (
            "huge Integer start",
            |f| f.variables[11].start = Some(3e9),
            |e| matches!(e, XmlError::InvalidStart { variable, .. } if variable == "count"),
        ),
        (
            "Boolean start 2",
            |f| f.variables[5].start = Some(2.0),
            |e| matches!(e, XmlError::InvalidStart { variable, .. } if variable == "enable"),
        ),
        (
            "start below min",
            |f| f.variables[1].start = Some(-1.0),
            |e| matches!(e, XmlError::InvalidStart { variable, .. } if variable == "m"),
        ),
        (
            "start above max",
            |f| f.variables[4].start = Some(2.0),
            |e| matches!(e, XmlError::InvalidStart { variable, .. } if variable == "mode"),
        ),
        (
            "min > max",
            |f| f.variables[1].max = Some(-1.0),
            |e| matches!(e, XmlError::InvalidRange { variable, .. } if variable == "m"),
        ),
        (
            "Boolean with max",
            |f| f.variables[5].max = Some(1.0),
            |e| matches!(e, XmlError::InvalidRange { variable, .. } if variable == "enable"),
        ),
        (
            "NaN min",
            |f| f.variables[3].min = Some(f64::NAN),
            |e| matches!(e, XmlError::InvalidRange { variable, .. } if variable == "alpha"),
        ),
        (
            "unit on Integer",
            |f| f.variables[4].unit = "m",
            |e| matches!(e, XmlError::UnitOnNonReal { variable } if variable == "mode"),
        ),
        (
            "undeclared unit",
            |f| f.variables[9].unit = "furlong",
            |e| matches!(e, XmlError::UndeclaredUnit { variable, unit } if variable == "x" && unit == "furlong"),
        ),
        (
            "undeclared display unit",
            |f| f.variables[9].display_unit = "deg",
            |e| matches!(e, XmlError::UndeclaredDisplayUnit { variable, unit, display_unit } if variable == "x" && unit == "m" && display_unit == "deg"),
        ),
        (
            "display unit without unit",
            |f| {
                f.variables[10].unit = "";
            },
            |e| matches!(e, XmlError::DisplayUnitWithoutUnit { variable, .. } if variable == "phi"),
        ),
        (
            "second independent",
            |f| {
                let mut t = f.variables[0].clone();
                t.name = "time2";
                t.value_reference = 50;
                f.variables.push(t);
            },
            |e| matches!(e, XmlError::MultipleIndependent { variable, other } if variable == "time2" && other == "time"),
        ),
        (
            "duplicate unit",
            |f| f.units[1].name = "s",
            |e| matches!(e, XmlError::InvalidUnit { unit, .. } if unit == "s"),
        ),
        (
            "zero unit factor",
            |f| f.units[2].base.as_mut().unwrap().factor = 0.0,
            |e| matches!(e, XmlError::InvalidUnit { unit, .. } if unit == "kg"),
        ),
        (
            "duplicate display unit",
            |f| {
                let d = f.units[4].display_units[0];
                f.units[4].display_units.push(d);
            },
            |e| matches!(e, XmlError::InvalidUnit { unit, .. } if unit == "rad"),
        ),
        (
            "empty unit name",
            |f| f.units[0].name = "",
            |e| matches!(e, XmlError::InvalidUnit { .. }),
        ),
        (
            "duplicate log category",
            |f| f.log_categories[1].name = "logStatusError",
            |e| matches!(e, XmlError::InvalidLogCategory { category, .. } if category == "logStatusError"),
        ),
        (
            "bad model identifier",
            |f| f.co_simulation.model_identifier = "Full Car",
            |e| matches!(e, XmlError::InvalidModelIdentifier { model_identifier } if model_identifier == "Full Car"),
        ),
        (
            "empty model name",
            |f| f.model_name = "",
            |e| matches!(e, XmlError::EmptyModelName),
        ),
        (
            "stop before start",
            |f| f.default_experiment.stop_time = 0.0,
            |e| matches!(e, XmlError::InvalidDefaultExperiment { .. }),
        ),
        (
            "zero tolerance",
            |f| f.default_experiment.tolerance = 0.0,
            |e| matches!(e, XmlError::InvalidDefaultExperiment { .. }),
        ),
        (
            "infinite step",
            |f| f.default_experiment.step_size = f64::INFINITY,
            |e| matches!(e, XmlError::InvalidDefaultExperiment { .. }),
        ),
    ];
    for (what, edit, expected) in cases {
        let mut fmu = sample();
        edit(&mut fmu);
        let e = fmu.validate().expect_err(what);
        assert!(expected(&e), "{what}: unexpected error {e:?}");
        assert_eq!(fmu.to_xml(DATE).unwrap_err(), e, "{what}: to_xml validates");
        // The message names what is wrong.
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn error_messages_name_the_variable() {
    let mut fmu = sample();
    fmu.variables[9].start = Some(0.0);
    assert_eq!(
        fmu.validate().unwrap_err().to_string(),
        "variable `x`: a start value is not allowed (initial calculated or independent variable)"
    );
    let mut fmu = sample();
    fmu.variables[1].variability = Variability::Continuous;
    assert_eq!(
        fmu.validate().unwrap_err().to_string(),
        "variable `m`: causality=\"parameter\" variability=\"continuous\" initial=(none) is not \
         allowed by FMI 2.0"
    );
}

#[test]
fn date_time_check() {
    for ok in [
        "2024-02-29T23:59:58Z",
        "2023-12-31T00:00:00Z",
        "2023-01-01T12:30:00.123Z",
        "2023-01-01T12:30:00",
        "2023-01-01T12:30:00+01:00",
        "2023-01-01T12:30:00-14:00",
        "12023-01-01T00:00:00Z",
        "-0044-03-15T12:00:00Z",
        "2000-02-29T00:00:00Z",
    ] {
        assert!(is_xs_date_time(ok), "{ok}");
    }
    for bad in [
        "",
        "2023-02-29T00:00:00Z",
        "1900-02-29T00:00:00Z",
        "2023-13-01T00:00:00Z",
        "2023-00-01T00:00:00Z",
        "2023-04-31T00:00:00Z",
        "2023-01-01 00:00:00Z",
        "2023-01-01T24:00:01Z",
        "2023-01-01T00:60:00Z",
        "2023-01-01T00:00:60Z",
        "2023-01-01T00:00:00.Z",
        "2023-01-01T00:00:00+15:00",
        "2023-01-01T00:00:00+1:00",
        "2023-01-01T00:00:00ZZ",
        "023-01-01T00:00:00Z",
        "02023-01-01T00:00:00Z",
        "0000-01-01T00:00:00Z",
        "2023-1-01T00:00:00Z",
        "2023-01-01",
    ] {
        assert!(!is_xs_date_time(bad), "{bad}");
    }
    assert_eq!(
        sample().to_xml("yesterday").unwrap_err(),
        XmlError::InvalidDateTime {
            value: "yesterday".into()
        }
    );
}

#[test]
fn structured_names() {
    for ok in [
        "z_u_fl",
        "a.b",
        "a[1].b[2,3]",
        "der(x)",
        "der(a.b,2)",
        "_x1",
    ] {
        assert!(is_structured_name(ok), "{ok}");
    }
    for bad in ["", "1x", "a..b", "a[]", "a[x]", "a b", "der()", "a.", "x-y"] {
        assert!(!is_structured_name(bad), "{bad}");
    }
}

/// Writes the sample's XML to the file named by `MODEL_DESCRIPTION_SAMPLE_XML`
/// (if set), for checking it by hand against the FMI 2.0 XSD.
#[test]
fn dump_sample_for_xsd_check() {
    if let Some(path) = std::env::var_os("MODEL_DESCRIPTION_SAMPLE_XML") {
        std::fs::write(path, sample().to_xml(DATE).unwrap()).unwrap();
    }
}

/// The FMI 2.0 text of both samples, byte for byte (by its FNV-1a hash):
/// refactoring the writer, or adding the FMI 3.0 one next to it, must not
/// change a single byte of the FMI 2.0 file. After a deliberate change of
/// the FMI 2.0 output, update the hashes (the test prints the new ones).
#[test]
fn fmi2_output_is_pinned() {
    let hash = |fmu: Fmu| {
        let mut h = Fnv128(FNV128_OFFSET);
        h.bytes(fmu.to_xml(DATE).unwrap().as_bytes());
        format!("{:032x}", h.0)
    };
    let (co_simulation, exchange) = (hash(sample()), hash(sample_exchange()));
    println!("sample: {co_simulation}, sample_exchange: {exchange}");
    assert_eq!(co_simulation, "51ce1dee43b30676d64d5ace67970e37");
    assert_eq!(exchange, "104c7ac56b8acfa552235e374946657c");
}

#[test]
fn fnv1a_128_reference_vectors() {
    let hash = |s: &str| {
        let mut h = Fnv128(FNV128_OFFSET);
        h.bytes(s.as_bytes());
        h.0
    };
    // From the FNV reference (draft-eastlake-fnv).
    assert_eq!(hash(""), 0x6c62272e07bb014262b821756295c58d);
    assert_eq!(hash("a"), 0xd228cb696f1a8caf78912b704e4a8964);
    assert_eq!(hash("foobar"), 0x343e1662793c64bf6f0d3597ba446f18);
}
