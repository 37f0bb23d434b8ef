<?xml version="1.0" encoding="utf-8"?>
<!-- Road -> FullCar for libcosim (examples/cosim/libcosim_run.py).
     Sources are relative to this file: the FMUs that `cargo xtask bundle`
     builds. Fixed-step (zero-order-hold Jacobi) coupling at 1 ms. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.001</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="road" source="../../target/fmu/Road.fmu" stepSize="0.001"/>
    <Simulator name="car" source="../../target/fmu/FullCar.fmu" stepSize="0.001">
      <InitialValues>
        <!-- 0 = the road comes from the inputs road_in_* -->
        <InitialValue variable="road_mode">
          <Integer value="0"/>
        </InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="road" name="z_fl"/>
      <Variable simulator="car" name="road_in_fl"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="road" name="z_fr"/>
      <Variable simulator="car" name="road_in_fr"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="road" name="z_rl"/>
      <Variable simulator="car" name="road_in_rl"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="road" name="z_rr"/>
      <Variable simulator="car" name="road_in_rr"/>
    </VariableConnection>
  </Connections>
</OspSystemStructure>
