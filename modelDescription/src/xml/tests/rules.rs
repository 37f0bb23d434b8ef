//! The validation of an `Fmu` before it is written: initials, legal
//! causality/variability/initial triples, every error, names and dates.

use super::*;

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
