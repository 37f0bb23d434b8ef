//! Road.fmu: the FMI 2.0 co-simulation and model-exchange exports of the
//! Road model ([`road::fmu::RoadFmu`]); everything else is in the `road`
//! crate and the FMI glue `fmi_export`.

fmi_export::export_fmi2_me!(road::fmu::RoadFmu);
fmi_export::export_fmi3!(road::fmu::RoadFmu);
