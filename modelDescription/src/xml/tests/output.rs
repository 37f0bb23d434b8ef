//! What the FMI 2.0 writer writes, and the GUID.

use super::*;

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
