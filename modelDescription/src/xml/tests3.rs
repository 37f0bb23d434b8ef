//! The FMI 3.0 writer, held against the FMI 2.0 file of the same [`Fmu`].

use std::collections::BTreeMap;

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use super::tests::{sample, sample_exchange};
use super::XmlError;
use crate::{Causality, Fmu, Unit, VarType, Variability};

const DATE: &str = "2024-02-29T23:59:58Z";

/// One element in document order: depth (the root is 0), tag, attributes.
#[derive(Debug)]
struct Node {
    depth: usize,
    tag: String,
    attrs: BTreeMap<String, String>,
}

/// Every element of a well-formed document (end names checked).
fn nodes(xml: &str) -> Vec<Node> {
    fn node(e: &BytesStart, depth: usize) -> Node {
        let attrs = e
            .attributes()
            .map(|a| {
                let a = a.expect("well-formed attribute");
                let value = a
                    .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                    .expect("attribute unescapes");
                (a.key.as_ref().to_string(), value.into_owned())
            })
            .collect();
        Node {
            depth,
            tag: e.name().as_ref().to_string(),
            attrs,
        }
    }
    let mut reader = Reader::from_str(xml);
    reader.config_mut().check_end_names = true;
    let (mut out, mut depth) = (Vec::new(), 0);
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Eof => break,
            Event::Start(e) => {
                out.push(node(&e, depth));
                depth += 1;
            }
            Event::Empty(e) => out.push(node(&e, depth)),
            Event::End(_) => depth -= 1,
            _ => {}
        }
    }
    assert_eq!(depth, 0);
    out
}

/// The children of the first element called `tag`.
fn children<'a>(nodes: &'a [Node], tag: &str) -> Vec<&'a Node> {
    let Some(start) = nodes.iter().position(|n| n.tag == tag) else {
        return vec![];
    };
    let depth = nodes[start].depth;
    nodes[start + 1..]
        .iter()
        .take_while(|n| n.depth > depth)
        .filter(|n| n.depth == depth + 1)
        .collect()
}

fn attr<'a>(n: &'a Node, key: &str) -> Option<&'a str> {
    n.attrs.get(key).map(String::as_str)
}

/// [`sample_exchange`] with value references 1000, 998, 996, ... so that
/// no value reference equals a ModelVariables index or its neighbour.
fn renumbered() -> Fmu {
    let mut fmu = sample_exchange();
    for (i, v) in fmu.variables.iter_mut().enumerate() {
        v.value_reference = 1000 - 2 * i as u32;
    }
    fmu
}

fn vr_of(fmu: &Fmu, name: &str) -> String {
    fmu.variable(name).unwrap().value_reference.to_string()
}

/// The value references of the ModelStructure elements called `tag`.
fn structure(nodes: &[Node], tag: &str) -> Vec<String> {
    children(nodes, "ModelStructure")
        .into_iter()
        .filter(|n| n.tag == tag)
        .map(|n| {
            assert_eq!(n.attrs.len(), 1, "only valueReference: {n:?}");
            attr(n, "valueReference").unwrap().to_string()
        })
        .collect()
}

#[test]
fn root_elements_and_token() {
    let fmu = renumbered();
    let xml = fmu.to_xml_fmi3(DATE).unwrap();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription"));
    let n = nodes(&xml);
    let root = &n[0];
    assert_eq!(root.tag, "fmiModelDescription");
    let keys: Vec<_> = root.attrs.keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        [
            "author",
            "description",
            "fmiVersion",
            "generationDateAndTime",
            "generationTool",
            "instantiationToken",
            "modelName",
            "variableNamingConvention",
            "version"
        ],
        "no guid, no numberOfEventIndicators"
    );
    assert_eq!(attr(root, "fmiVersion"), Some("3.0"));
    assert_eq!(attr(root, "modelName"), Some("Sample"));
    assert_eq!(attr(root, "generationDateAndTime"), Some(DATE));
    assert_eq!(attr(root, "variableNamingConvention"), Some("structured"));
    // The token is the FMI 2.0 guid, to the character: one binary checks it.
    let fmi2 = nodes(&fmu.to_xml(DATE).unwrap());
    assert_eq!(attr(root, "instantiationToken"), attr(&fmi2[0], "guid"));
    assert_eq!(attr(root, "instantiationToken"), Some(fmu.guid().as_str()));
    let top: Vec<_> = children(&n, "fmiModelDescription")
        .iter()
        .map(|n| n.tag.as_str())
        .collect();
    assert_eq!(
        top,
        [
            "ModelExchange",
            "CoSimulation",
            "UnitDefinitions",
            "LogCategories",
            "DefaultExperiment",
            "ModelVariables",
            "ModelStructure"
        ]
    );
    assert!(!fmu
        .to_xml_fmi3("")
        .unwrap()
        .contains("generationDateAndTime"));
    assert!(matches!(
        fmu.to_xml_fmi3("yesterday"),
        Err(XmlError::InvalidDateTime { .. })
    ));
}

#[test]
fn capability_flags_as_fmi3_spells_them() {
    let n = nodes(&renumbered().to_xml_fmi3(DATE).unwrap());
    let flags = |tag: &str| -> Vec<(String, String)> {
        let node = n.iter().find(|n| n.tag == tag).unwrap();
        node.attrs
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect()
    };
    let expect = |pairs: &[(&str, &str)]| -> Vec<(String, String)> {
        let mut v: Vec<_> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        v.sort();
        v
    };
    let common = [
        ("modelIdentifier", "Sample"),
        ("needsExecutionTool", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canGetAndSetFMUState", "true"),
        ("canSerializeFMUState", "false"),
        ("providesDirectionalDerivatives", "false"),
        ("providesAdjointDerivatives", "false"),
    ];
    let cs: Vec<_> = common
        .iter()
        .copied()
        .chain([
            ("canHandleVariableCommunicationStepSize", "true"),
            ("maxOutputDerivativeOrder", "1"),
            ("providesIntermediateUpdate", "false"),
            ("mightReturnEarlyFromDoStep", "false"),
            ("canReturnEarlyAfterIntermediateUpdate", "false"),
            ("hasEventMode", "false"),
        ])
        .collect();
    assert_eq!(flags("CoSimulation"), expect(&cs));
    let me: Vec<_> = common
        .iter()
        .copied()
        .chain([
            ("needsCompletedIntegratorStep", "true"),
            ("providesEvaluateDiscreteStates", "false"),
        ])
        .collect();
    assert_eq!(flags("ModelExchange"), expect(&me));

    // Co-simulation only: no ModelExchange element.
    let xml = sample().to_xml_fmi3(DATE).unwrap();
    assert!(!xml.contains("<ModelExchange"));
    assert!(xml.contains("<CoSimulation"));
}

/// Every variable of the FMI 3.0 file says what the FMI 2.0 file says:
/// same order, name, value reference, causality, variability, initial,
/// unit, displayUnit, min, max and start; the type by its FMI 3.0 name.
#[test]
fn variables_mirror_the_fmi2_file() {
    let fmu = renumbered();
    let n3 = nodes(&fmu.to_xml_fmi3(DATE).unwrap());
    let n2 = nodes(&fmu.to_xml(DATE).unwrap());
    let v3 = children(&n3, "ModelVariables");
    let sv2: Vec<_> = children(&n2, "ModelVariables")
        .into_iter()
        .filter(|n| n.tag == "ScalarVariable")
        .collect();
    assert_eq!(v3.len(), fmu.variables.len());
    assert_eq!(sv2.len(), fmu.variables.len());
    // each ScalarVariable has one child, its type element
    let types2: Vec<_> = n2
        .iter()
        .filter(|n| n.depth == 3 && ["Real", "Integer", "Boolean"].contains(&n.tag.as_str()))
        .collect();
    assert_eq!(types2.len(), fmu.variables.len());
    for (((v, e3), s2), t2) in fmu.variables.iter().zip(&v3).zip(&sv2).zip(&types2) {
        assert_eq!(e3.tag, v.ty.as_fmi3_str(), "{}", v.name);
        let fmi3_name = match t2.tag.as_str() {
            "Real" => "Float64",
            "Integer" => "Int32",
            _ => "Boolean",
        };
        assert_eq!(e3.tag, fmi3_name, "{}", v.name);
        let mut merged: BTreeMap<String, String> = s2.attrs.clone();
        merged.extend(t2.attrs.clone());
        let mut fmi3 = e3.attrs.clone();
        // the one attribute whose meaning changed: checked below
        merged.remove("derivative");
        fmi3.remove("derivative");
        assert_eq!(fmi3, merged, "{}", v.name);
    }
    let by_name = |name: &str| v3.iter().find(|n| attr(n, "name") == Some(name)).unwrap();
    assert_eq!(attr(by_name("enable"), "start"), Some("true"));
    assert_eq!(attr(by_name("flag"), "start"), Some("false"));
    assert_eq!(attr(by_name("count"), "start"), Some("-3"));
    assert_eq!(attr(by_name("mode"), "max"), Some("1"));
    assert_eq!(attr(by_name("k"), "start"), Some("2350000.0"));
    assert_eq!(attr(by_name("phi"), "displayUnit"), Some("deg"));
    assert_eq!(attr(by_name("time"), "causality"), Some("independent"));
    assert_eq!(
        attr(by_name("m"), "description"),
        Some("body mass <sprung> & \"quoted\"")
    );
    // FMI 2.0 forbids `initial` on inputs and FMI 3.0 defaults it to exact:
    // omitted in both.
    assert_eq!(attr(by_name("u"), "initial"), None);
}

#[test]
fn derivative_is_the_value_reference_of_the_state() {
    let fmu = renumbered();
    let n3 = nodes(&fmu.to_xml_fmi3(DATE).unwrap());
    let v3 = children(&n3, "ModelVariables");
    let derivative = |name: &str| {
        let e = v3.iter().find(|n| attr(n, "name") == Some(name)).unwrap();
        attr(e, "derivative").map(str::to_string)
    };
    assert_eq!(derivative("der(z)"), Some(vr_of(&fmu, "z")));
    assert_eq!(derivative("der(x)"), Some(vr_of(&fmu, "x")));
    assert_eq!(vr_of(&fmu, "x"), "982", "not the index 10 of FMI 2.0");
    let with_derivative = v3.iter().filter(|n| n.attrs.contains_key("derivative"));
    assert_eq!(with_derivative.count(), 2);
    // The FMI 2.0 file keeps the 1-based index.
    let fmi2 = fmu.to_xml(DATE).unwrap();
    assert!(fmi2.contains("derivative=\"15\"") && fmi2.contains("derivative=\"10\""));
}

#[test]
fn model_structure_by_value_reference() {
    let fmu = renumbered();
    let n = nodes(&fmu.to_xml_fmi3(DATE).unwrap());
    let vrs = |names: &[&str]| -> Vec<String> { names.iter().map(|n| vr_of(&fmu, n)).collect() };
    assert_eq!(
        structure(&n, "Output"),
        vrs(&["x", "phi", "count", "x_guess"])
    );
    // in table order: the order of the continuous-state vector
    assert_eq!(
        structure(&n, "ContinuousStateDerivative"),
        vrs(&["der(z)", "der(x)"])
    );
    // k_bar (calculated parameter), the outputs with initial calculated or
    // approx (x is a state too, listed once), the derivatives; not z
    // (a state with initial exact), not count (exact), not the indicators.
    assert_eq!(
        structure(&n, "InitialUnknown"),
        vrs(&["k_bar", "x", "phi", "x_guess", "der(z)", "der(x)"])
    );
    assert_eq!(structure(&n, "EventIndicator"), vrs(&["gap", "contact"]));
    let order: Vec<_> = children(&n, "ModelStructure")
        .iter()
        .map(|n| n.tag.as_str())
        .collect();
    let mut grouped = order.clone();
    grouped.dedup();
    assert_eq!(
        grouped,
        [
            "Output",
            "ContinuousStateDerivative",
            "InitialUnknown",
            "EventIndicator"
        ],
        "the schema's order, each list in one run"
    );
    // The same lists as the FMI 2.0 file, mapped from indices.
    let by_index = |ix: Vec<usize>| -> Vec<String> {
        ix.iter()
            .map(|&i| (1000 - 2 * (i - 1)).to_string())
            .collect()
    };
    assert_eq!(structure(&n, "Output"), by_index(fmu.output_indices()));
    assert_eq!(
        structure(&n, "InitialUnknown"),
        by_index(fmu.initial_unknown_indices())
    );
    assert_eq!(fmu.event_indicator_indices(), [18, 19]);
}

#[test]
fn empty_model_structure_is_one_empty_element() {
    let mut fmu = sample();
    fmu.variables.retain(|v| {
        !matches!(
            v.causality,
            Causality::Output | Causality::CalculatedParameter
        )
    });
    let xml = fmu.to_xml_fmi3("").unwrap();
    assert!(xml.contains("<ModelStructure/>"), "{xml}");
}

#[test]
fn units_are_written_as_in_fmi2() {
    let mut fmu = sample_exchange();
    // a unit the SI base units cannot express: no BaseUnit element
    fmu.units.push(Unit {
        name: "N.s0.5/m0.5",
        base: None,
        display_units: vec![],
    });
    let block = |xml: &str| {
        let start = xml.find("<UnitDefinitions>").unwrap();
        let end = xml.find("</UnitDefinitions>").unwrap();
        xml[start..end].to_string()
    };
    let fmi3 = fmu.to_xml_fmi3(DATE).unwrap();
    assert_eq!(block(&fmi3), block(&fmu.to_xml(DATE).unwrap()));
    let n = nodes(&fmi3);
    let units = children(&n, "UnitDefinitions");
    assert_eq!(units.len(), fmu.units.len());
    let odd = n
        .iter()
        .position(|n| n.tag == "Unit" && attr(n, "name") == Some("N.s0.5/m0.5"))
        .unwrap();
    assert!(
        n.get(odd + 1).is_none_or(|next| next.depth <= n[odd].depth),
        "no BaseUnit"
    );
    let deg = n
        .iter()
        .position(|n| n.tag == "Unit" && attr(n, "name") == Some("deg"))
        .unwrap();
    assert_eq!(n[deg + 1].tag, "BaseUnit");
    assert_eq!(attr(&n[deg + 1], "rad"), Some("1"));
    assert_eq!(attr(&n[deg + 1], "factor"), Some("0.017453292519943295"));
}

/// The FMI 2.0 file does not see the event-indicator flags (it only counts
/// indicators, on ModelExchange), so marking rows changes none of its bytes.
#[test]
fn fmi2_file_ignores_event_indicator_flags() {
    let marked = sample_exchange();
    let mut unmarked = marked.clone();
    unmarked
        .variables
        .iter_mut()
        .for_each(|v| v.event_indicator = false);
    assert_eq!(marked.to_xml(DATE).unwrap(), unmarked.to_xml(DATE).unwrap());
    assert_eq!(marked.guid(), unmarked.guid());
    let fmi2 = marked.to_xml(DATE).unwrap();
    for fmi3_only in [
        "<EventIndicator",
        "instantiationToken",
        "FMUState",
        "<Float64",
    ] {
        assert!(!fmi2.contains(fmi3_only), "{fmi3_only} in the FMI 2.0 file");
    }
    assert!(fmi2.contains("numberOfEventIndicators=\"2\""));
}

#[test]
fn fmi3_only_rules() {
    type Edit = fn(&mut Fmu);
    type Expected = fn(&XmlError) -> bool;
    let cases: [(&str, Edit, Expected); 6] = [
        (
            "no independent variable",
            |f| f.variables[0].causality = Causality::Local,
            |e| matches!(e, XmlError::MissingIndependent),
        ),
        (
            "an input as a state",
            // der(z) names u (index 8), a continuous Real input
            |f| f.variables[15].derivative = Some(8),
            |e| matches!(e, XmlError::InvalidState { variable, causality: Causality::Input } if variable == "u"),
        ),
        (
            "an output as event indicator",
            |f| f.variables[9].event_indicator = true,
            |e| matches!(e, XmlError::InvalidEventIndicator { variable, .. } if variable == "x"),
        ),
        (
            "a discrete event indicator",
            |f| {
                f.variables[17].variability = Variability::Discrete;
                f.variables[17].ty = VarType::Integer;
                f.variables[17].unit = "";
            },
            |e| matches!(e, XmlError::InvalidEventIndicator { variable, .. } if variable == "gap"),
        ),
        (
            "a state as event indicator",
            |f| f.variables[14].event_indicator = true,
            |e| matches!(e, XmlError::InvalidEventIndicator { variable, .. } if variable == "z"),
        ),
        (
            "a count that disagrees",
            |f| {
                f.model_exchange
                    .as_mut()
                    .unwrap()
                    .number_of_event_indicators = 3
            },
            |e| {
                matches!(
                    e,
                    XmlError::EventIndicatorCount {
                        declared: 3,
                        variables: 2
                    }
                )
            },
        ),
    ];
    for (what, edit, expected) in cases {
        let mut fmu = sample_exchange();
        edit(&mut fmu);
        let e = fmu.to_xml_fmi3(DATE).unwrap_err();
        assert!(expected(&e), "{what}: {e:?}");
        assert_eq!(fmu.validate_fmi3().unwrap_err(), e, "{what}");
        assert!(!e.to_string().is_empty());
        // FMI 2.0 has none of these rules
        fmu.to_xml(DATE)
            .unwrap_or_else(|e| panic!("{what}: FMI 2.0 refuses too: {e}"));
    }
}

/// Writes the FMI 3.0 XML of [`sample_exchange`] to the file named by
/// `MODEL_DESCRIPTION_SAMPLE_FMI3_XML` (if set), for checking it against
/// the FMI 3.0 XSD and with FMPy.
#[test]
fn dump_sample_for_fmi3_check() {
    if let Some(path) = std::env::var_os("MODEL_DESCRIPTION_SAMPLE_FMI3_XML") {
        std::fs::write(path, renumbered().to_xml_fmi3(DATE).unwrap()).unwrap();
    }
}
