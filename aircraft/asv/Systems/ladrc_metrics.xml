<?xml version="1.0"?>
<!--
  Performance indexes of a flight of the ladrc-ppc system (Systems/ladrc_ppc.xml), accumulated
  inside JSBSim at every controller sample, as asv_jsbsim.sim.metrics does in Python:

    AV  = sum|e1| / n, SD from sum e1^2 (eqs. 52-53), ACC = h sum u^2 (eq. 54),
    CT  = the first sample index from which |e1| <= tol holds for hold samples (tol 1e-6 and
          1e-3 deg), the settling time from the last sample outside 1e-3 deg,
    max |e1|/rho and the samples with |e1| >= rho (LADRC-PPC funnel),

  with e1 = x1c - x1 = ladrc/cmd-deg - (theta - theta_op) (true attitude), u = ladrc/u.
  Outputs ladrc/m/*: sums and sample indexes; asv_jsbsim turns them into its Metrics
  (divide by n, times h). Include after ladrc_ppc (it reads the sample just computed).

  Flight envelope: at the first sample outside it (|theta - theta_op|, |q|, |alpha| limits,
  Mach and altitude ranges) ladrc/m/diverged-sec is set to that sample's index and every index
  is copied to ladrc/m/at-divergence/* before that sample is added: the indexes of the samples
  inside the envelope, as the Python loop reports them. The accumulation itself goes on.

  Parameters (properties, set before engaging): ladrc/m/tol-deg, ladrc/m/tol-loose-deg,
  ladrc/m/hold-samples and the ladrc/m/env/* limits. asv_jsbsim writes its own values before
  every flight; the defaults below are those of asv_jsbsim.sim.metrics and sim.envelope
  (a test checks that they agree).
-->
<system name="ladrc-metrics">
  <property value="1e-6">   ladrc/m/tol-deg </property>
  <property value="1e-3">   ladrc/m/tol-loose-deg </property>
  <property value="10">     ladrc/m/hold-samples </property>
  <property value="60">     ladrc/m/env/theta-max-deg </property>
  <property value="1000">   ladrc/m/env/q-max-deg_sec </property>
  <property value="30">     ladrc/m/env/alpha-max-deg </property>
  <property value="0.5">    ladrc/m/env/mach-min </property>
  <property value="10">     ladrc/m/env/mach-max </property>
  <property value="0">      ladrc/m/env/altitude-min-m </property>
  <property value="40000">  ladrc/m/env/altitude-max-m </property>

  <property value="0">  ladrc/m/abs-e-deg </property>
  <property value="0">  ladrc/m/sum-abs-e </property>
  <property value="0">  ladrc/m/sum-sq-e </property>
  <property value="0">  ladrc/m/sum-u2 </property>
  <property value="-1"> ladrc/m/last-out-sec </property>
  <property value="-1"> ladrc/m/ct-sec </property>
  <property value="-1"> ladrc/m/last-out-loose-sec </property>
  <property value="-1"> ladrc/m/ct-loose-sec </property>
  <property value="0">  ladrc/m/max-e-over-rho </property>
  <property value="0">  ladrc/m/violations </property>
  <property value="-1"> ladrc/m/diverged-sec </property>
  <property value="0.0095"> ladrc/m/hold-sec </property>
  <property value="0">  ladrc/m/diverging </property>

  <channel name="ladrc-metrics-start" execute="ladrc/starting">
    <fcs_function name="ladrc/m/reset-zero">
      <function> <v> 0 </v> </function>
      <output> ladrc/m/sum-abs-e </output> <output> ladrc/m/sum-sq-e </output>
      <output> ladrc/m/sum-u2 </output> <output> ladrc/m/max-e-over-rho </output>
      <output> ladrc/m/violations </output>
    </fcs_function>
    <fcs_function name="ladrc/m/hold-sec">  <!-- (hold - 0.5) h: "n - last >= hold" on times k h -->
      <function> <product> <difference> <p> ladrc/m/hold-samples </p> <v> 0.5 </v> </difference> <p> ladrc/k/h </p> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/last-out-sec">  <!-- "sample -1": one period before the engage time -->
      <function> <difference> <p> simulation/sim-time-sec </p> <p> ladrc/k/h </p> </difference> </function>
      <output> ladrc/m/last-out-loose-sec </output>
    </fcs_function>
    <fcs_function name="ladrc/m/reset-minus-one">
      <function> <v> -1 </v> </function>
      <output> ladrc/m/ct-sec </output> <output> ladrc/m/ct-loose-sec </output>
      <output> ladrc/m/diverged-sec </output>
    </fcs_function>
  </channel>

  <channel name="ladrc-metrics-envelope" execute="ladrc/sample">
    <fcs_function name="ladrc/m/diverging">  <!-- first sample outside the envelope -->
      <function>
        <and>
          <lt> <p> ladrc/m/diverged-sec </p> <v> 0 </v> </lt>
          <not>
            <and>
              <lt> <abs> <difference> <p> attitude/theta-deg </p> <p> ladrc/theta-op-deg </p> </difference> </abs>
                   <p> ladrc/m/env/theta-max-deg </p> </lt>
              <lt> <abs> <product> <p> velocities/q-rad_sec </p> <v> 57.29577951308232 </v> </product> </abs>
                   <p> ladrc/m/env/q-max-deg_sec </p> </lt>
              <lt> <abs> <p> aero/alpha-deg </p> </abs> <p> ladrc/m/env/alpha-max-deg </p> </lt>
              <gt> <p> velocities/mach </p> <p> ladrc/m/env/mach-min </p> </gt>
              <lt> <p> velocities/mach </p> <p> ladrc/m/env/mach-max </p> </lt>
              <gt> <p> position/h-sl-meters </p> <p> ladrc/m/env/altitude-min-m </p> </gt>
              <lt> <p> position/h-sl-meters </p> <p> ladrc/m/env/altitude-max-m </p> </lt>
            </and>
          </not>
        </and>
      </function>
    </fcs_function>
  </channel>

  <channel name="ladrc-metrics-divergence" execute="ladrc/m/diverging">
    <fcs_function name="ladrc/m/diverged-sec"> <function> <p> simulation/sim-time-sec </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/sum-abs-e"> <function> <p> ladrc/m/sum-abs-e </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/sum-sq-e"> <function> <p> ladrc/m/sum-sq-e </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/sum-u2"> <function> <p> ladrc/m/sum-u2 </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/last-out-sec"> <function> <p> ladrc/m/last-out-sec </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/ct-sec"> <function> <p> ladrc/m/ct-sec </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/last-out-loose-sec"> <function> <p> ladrc/m/last-out-loose-sec </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/ct-loose-sec"> <function> <p> ladrc/m/ct-loose-sec </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/max-e-over-rho"> <function> <p> ladrc/m/max-e-over-rho </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/violations"> <function> <p> ladrc/m/violations </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/clamp-count"> <function> <p> ladrc/clamp-count </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/yield-count"> <function> <p> ladrc/yield-count </p> </function> </fcs_function>
    <!-- the state that left the envelope -->
    <fcs_function name="ladrc/m/at-divergence/theta-deg"> <function> <p> attitude/theta-deg </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/q-rad_sec"> <function> <p> velocities/q-rad_sec </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/alpha-deg"> <function> <p> aero/alpha-deg </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/mach"> <function> <p> velocities/mach </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/altitude-m"> <function> <p> position/h-sl-meters </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/diverging"> <function> <v> 0 </v> </function> </fcs_function>
  </channel>

  <channel name="ladrc-metrics" execute="ladrc/sample">
    <fcs_function name="ladrc/m/abs-e-deg">
      <function>
        <abs> <difference> <p> ladrc/cmd-deg </p>
          <difference> <p> attitude/theta-deg </p> <p> ladrc/theta-op-deg </p> </difference> </difference> </abs>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/m/sum-abs-e">
      <function> <sum> <p> ladrc/m/sum-abs-e </p> <p> ladrc/m/abs-e-deg </p> </sum> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/sum-sq-e">
      <function> <sum> <p> ladrc/m/sum-sq-e </p>
        <product> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/abs-e-deg </p> </product> </sum> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/sum-u2">
      <function> <sum> <p> ladrc/m/sum-u2 </p> <product> <p> ladrc/u </p> <p> ladrc/u </p> </product> </sum> </function>
    </fcs_function>
    <!-- CT: the last sample outside the tolerance, then the first n with n - last >= hold -->
    <fcs_function name="ladrc/m/last-out-sec">
      <function> <ifthen> <le> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/tol-deg </p> </le>
                   <p> ladrc/m/last-out-sec </p> <p> simulation/sim-time-sec </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/ct-sec">
      <function>
        <ifthen> <and> <lt> <p> ladrc/m/ct-sec </p> <v> 0 </v> </lt>
                       <ge> <difference> <p> simulation/sim-time-sec </p> <p> ladrc/m/last-out-sec </p> </difference>
                            <p> ladrc/m/hold-sec </p> </ge> </and>
          <p> simulation/sim-time-sec </p> <p> ladrc/m/ct-sec </p> </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/m/last-out-loose-sec">
      <function> <ifthen> <le> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/tol-loose-deg </p> </le>
                   <p> ladrc/m/last-out-loose-sec </p> <p> simulation/sim-time-sec </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/ct-loose-sec">
      <function>
        <ifthen> <and> <lt> <p> ladrc/m/ct-loose-sec </p> <v> 0 </v> </lt>
                       <ge> <difference> <p> simulation/sim-time-sec </p> <p> ladrc/m/last-out-loose-sec </p> </difference>
                            <p> ladrc/m/hold-sec </p> </ge> </and>
          <p> simulation/sim-time-sec </p> <p> ladrc/m/ct-loose-sec </p> </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/m/max-e-over-rho">
      <function> <max> <p> ladrc/m/max-e-over-rho </p>
        <quotient> <p> ladrc/m/abs-e-deg </p> <p> ladrc/rho-deg </p> </quotient> </max> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/violations">
      <function> <sum> <p> ladrc/m/violations </p>
        <ge> <quotient> <p> ladrc/m/abs-e-deg </p> <p> ladrc/rho-deg </p> </quotient> <v> 1 </v> </ge> </sum> </function>
    </fcs_function>
  </channel>
</system>
