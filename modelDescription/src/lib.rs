//! The FMI 2.0 and FMI 3.0 `modelDescription.xml` (co-simulation, and Model
//! Exchange when an FMU declares it), as Rust data.
//!
//! A model crate describes its interface once, as an [`Fmu`] value built from
//! its own variable table; this crate turns that value into the FMI 2.0 file
//! ([`Fmu::to_xml`]), the FMI 3.0 file ([`Fmu::to_xml_fmi3`]) and a GUID
//! that changes exactly when the interface changes ([`Fmu::guid`]; the FMI
//! 3.0 instantiationToken is the same string, so one binary checks one
//! token for both). Nothing here knows about any particular model.

mod xml;

pub use xml::XmlError;

/// FMI 2.0 scalar variable types used by this project.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

/// `causality` attribute of a ScalarVariable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// `variability` attribute of a ScalarVariable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// `initial` attribute of a ScalarVariable (omitted when `None`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// One ScalarVariable. Value references are given by the model's table.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub value_reference: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    /// Start value; Integer and Boolean starts are stored as f64 (0/1 for Boolean).
    pub start: Option<f64>,
    /// Unit name (Real only); must be declared in [`Fmu::units`]. Empty = none.
    pub unit: &'static str,
    /// Display unit name (Real only); must be declared for `unit`. Empty = none.
    pub display_unit: &'static str,
    pub description: &'static str,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// For a state derivative: the 1-based ModelVariables index of its
    /// state (the `derivative` attribute of the FMI 2.0 Real element; FMI
    /// 3.0 writes the state's value reference instead). Real and continuous
    /// only; the derivatives in table order are the state vector of Model
    /// Exchange.
    pub derivative: Option<usize>,
    /// An event indicator of Model Exchange (FMI 3.0 lists these in
    /// ModelStructure `<EventIndicator>`; FMI 2.0 only counts them).
    pub event_indicator: bool,
}

/// Exponents of the SI base units, with factor and offset (FMI 2.0 BaseUnit).
///
/// `Default` is the dimensionless unit `1`: all exponents 0, factor 1, offset 0,
/// so `BaseUnit { m: 1, ..Default::default() }` is the metre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    /// value in the base unit = factor * value + offset
    pub factor: f64,
    pub offset: f64,
}

/// A DisplayUnit of a Unit: display value = factor * value + offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
    pub offset: f64,
}

/// A UnitDefinitions entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    /// None for a unit that SI base units cannot express (non-integer exponents)
    pub base: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

/// A LogCategories entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogCategory {
    pub name: &'static str,
    pub description: &'static str,
}

/// The DefaultExperiment element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub tolerance: f64,
    pub step_size: f64,
}

/// Attributes of the CoSimulation element.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CoSimulation {
    pub model_identifier: &'static str,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
}

/// Attributes of the ModelExchange element, with the one root attribute
/// that only Model Exchange gives meaning to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelExchange {
    pub model_identifier: &'static str,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    /// numberOfEventIndicators (an attribute of the root element)
    pub number_of_event_indicators: usize,
}

/// The whole interface of one FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct Fmu {
    pub model_name: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    pub generation_tool: &'static str,
    /// The ModelExchange element, when the binary serves Model Exchange too.
    pub model_exchange: Option<ModelExchange>,
    pub co_simulation: CoSimulation,
    pub units: Vec<Unit>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: DefaultExperiment,
    pub variables: Vec<Variable>,
}

impl Default for BaseUnit {
    fn default() -> Self {
        BaseUnit {
            kg: 0,
            m: 0,
            s: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0,
        }
    }
}

impl BaseUnit {
    /// kg^kg m^m s^s rad^rad with factor 1 and offset 0.
    pub const fn si(kg: i32, m: i32, s: i32, rad: i32) -> BaseUnit {
        BaseUnit {
            kg,
            m,
            s,
            rad,
            factor: 1.0,
            offset: 0.0,
        }
    }
}

impl Unit {
    /// A coherent SI unit: kg^kg m^m s^s rad^rad, no display units.
    pub fn si(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> Unit {
        Unit {
            name,
            base: Some(BaseUnit::si(kg, m, s, rad)),
            display_units: vec![],
        }
    }

    /// The degree: rad with factor pi/180 (value in rad = pi/180 * value in deg).
    pub fn deg() -> Unit {
        Unit {
            name: "deg",
            base: Some(BaseUnit {
                factor: std::f64::consts::PI / 180.0,
                ..BaseUnit::si(0, 0, 0, 1)
            }),
            display_units: vec![],
        }
    }

    /// The unit with one more display unit (display = factor * value + offset).
    pub fn shown_in(mut self, name: &'static str, factor: f64) -> Unit {
        self.display_units.push(DisplayUnit {
            name,
            factor,
            offset: 0.0,
        });
        self
    }
}

impl VarType {
    /// The element name in ModelVariables: `Real`, `Integer` or `Boolean`.
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        }
    }
}

impl VarType {
    /// The FMI 3.0 element name in ModelVariables: `Float64`, `Int32` or
    /// `Boolean` (the widths FMI 2.0's Real and Integer have).
    pub fn as_fmi3_str(self) -> &'static str {
        match self {
            VarType::Real => "Float64",
            VarType::Integer => "Int32",
            VarType::Boolean => "Boolean",
        }
    }
}

impl Causality {
    /// The attribute value as written in the XML, e.g. `calculatedParameter`.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

impl Variability {
    /// The attribute value as written in the XML, e.g. `continuous`.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    /// The attribute value as written in the XML, e.g. `exact`.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

impl Variable {
    /// The `initial` in force: the explicit one if given, else the FMI 2.0
    /// default for this (causality, variability) pair. `None` where the
    /// standard allows no `initial` (inputs, the independent variable) and
    /// for illegal pairs (which [`Fmu::validate`] refuses).
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial
            .or_else(|| xml::default_initial(self.causality, self.variability))
    }
}

impl Fmu {
    /// The variable called `name`, if any.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// 1-based ModelVariables indices of the `Outputs` of the ModelStructure:
    /// every causality="output" variable, in table order.
    pub fn output_indices(&self) -> Vec<usize> {
        self.indices_where(|v| v.causality == Causality::Output)
    }

    /// 1-based ModelVariables indices of the `Derivatives` of the
    /// ModelStructure: every variable with a `derivative` attribute, in
    /// table order (the order of the continuous-state vector).
    pub fn derivative_indices(&self) -> Vec<usize> {
        self.indices_where(|v| v.derivative.is_some())
    }

    /// 1-based ModelVariables indices of the event indicators, in table
    /// order: FMI 3.0's ModelStructure `<EventIndicator>` list, the order
    /// of fmi3GetEventIndicators.
    pub fn event_indicator_indices(&self) -> Vec<usize> {
        self.indices_where(|v| v.event_indicator)
    }

    /// 1-based ModelVariables indices of the `InitialUnknowns` of the
    /// ModelStructure as FMI 2.0 prescribes (section 2.2.8): outputs whose
    /// initial is approx or calculated (explicit or by default), all
    /// calculated parameters, and the continuous states and state
    /// derivatives whose initial is approx or calculated, in table order.
    /// Without derivatives (co-simulation only) the last two are empty.
    /// FMI 3.0 (section 2.4.8, `<InitialUnknown>`) asks for the same set
    /// here, as this crate has no clocked variables; event indicators are
    /// never in it (they are local and neither states nor derivatives,
    /// [`Fmu::validate_fmi3`]).
    pub fn initial_unknown_indices(&self) -> Vec<usize> {
        let states: Vec<usize> = self.variables.iter().filter_map(|v| v.derivative).collect();
        let unknown_initial = |v: &Variable| {
            matches!(
                v.effective_initial(),
                Some(Initial::Approx | Initial::Calculated)
            )
        };
        self.variables
            .iter()
            .enumerate()
            .filter(|(i, v)| match v.causality {
                Causality::Output => unknown_initial(v),
                Causality::CalculatedParameter => true,
                _ => (v.derivative.is_some() || states.contains(&(i + 1))) && unknown_initial(v),
            })
            .map(|(i, _)| i + 1)
            .collect()
    }

    fn indices_where(&self, keep: impl Fn(&Variable) -> bool) -> Vec<usize> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| keep(v))
            .map(|(i, _)| i + 1)
            .collect()
    }
}
