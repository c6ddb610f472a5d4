<?xml version="1.0"?>
<!--
  Performance indexes of a flight of the ladrc-ppc system (Systems/ladrc_ppc.xml), accumulated
  inside JSBSim at every controller sample, as asv_jsbsim.sim.metrics does in Python:

    AV  = sum|e1| / n, SD from sum e1^2 (eqs. 52-53), ACC = h sum u^2 (eq. 54),
    CT  = the first sample index from which |e1| <= tol holds for hold samples (tol 1e-6 and
          1e-3 deg), the settling time from the last sample outside each tolerance,
    max |e1|/rho and the samples with |e1|/rho >= 1 (LADRC-PPC funnel),

  with e1 = x1c - x1 = ladrc/cmd-deg - ladrc/y-deg (true attitude), u = ladrc/u.
  Outputs ladrc/m/*: sums, sample times and flags; asv_jsbsim turns them into its Metrics
  (divide by n, times h). Include after ladrc_ppc (it reads the sample just computed).

  Cost. Only the three sums and one test run at every sample. The test (ladrc/m/event) fires
  when |e1| crosses a tolerance, a CT hold completes, |e1|/rho reaches the running maximum (or
  1), or the flight leaves the envelope; the bookkeeping runs in those samples only. Between
  events: ladrc/m/in-tight, ladrc/m/in-loose = 1 while |e1| is inside that tolerance; the last
  sample outside it is ladrc/m/last-out*-sec while inside, and the latest sample while outside.
  ct-sec, ct-loose-sec: the time of the sample that completed the hold (-1: not yet).

  Flight envelope: at the first sample outside it (|theta - theta_op|, |q|, |alpha| limits,
  Mach and altitude ranges, tested as |x - mid| < half-width) ladrc/m/diverged-sec is set to that sample's time and every index
  is copied to ladrc/m/at-divergence/* before that sample is added: the indexes of the samples
  inside the envelope, as the Python loop reports them. The accumulation itself goes on.

  Parameters (properties, set before engaging): ladrc/m/tol-deg, ladrc/m/tol-loose-deg
  (tol-deg < tol-loose-deg), ladrc/m/hold-samples and the ladrc/m/env/* limits. asv_jsbsim
  writes its own values before every flight; the defaults below are those of
  asv_jsbsim.sim.metrics and sim.envelope (a test checks that they agree).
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
  <property value="0">  ladrc/m/in-tight </property>
  <property value="0">  ladrc/m/in-loose </property>
  <property value="1e30"> ladrc/m/deadline-sec </property>
  <property value="1e30"> ladrc/m/deadline-loose-sec </property>
  <property value="1e30"> ladrc/m/deadline-min-sec </property>
  <property value="1e-3"> ladrc/m/lo-deg </property>
  <property value="1e30"> ladrc/m/hi-deg </property>
  <property value="0">  ladrc/m/ratio-gate </property>
  <property value="0">  ladrc/m/max-e-over-rho </property>
  <property value="0">  ladrc/m/violations </property>
  <property value="-1"> ladrc/m/diverged-sec </property>
  <property value="0.0085"> ladrc/m/hold-after-sec </property>
  <property value="0">  ladrc/m/event </property>
  <property value="0">  ladrc/m/diverging </property>

  <channel name="ladrc-metrics-start" execute="ladrc/starting">
    <fcs_function name="ladrc/m/reset-zero">
      <function> <v> 0 </v> </function>
      <output> ladrc/m/sum-abs-e </output> <output> ladrc/m/sum-sq-e </output>
      <output> ladrc/m/sum-u2 </output> <output> ladrc/m/max-e-over-rho </output>
      <output> ladrc/m/violations </output> <output> ladrc/m/in-tight </output>
      <output> ladrc/m/in-loose </output> <output> ladrc/m/event </output>
    </fcs_function>
    <!-- a hold entered at sample n completes at n + hold - 1: at t_n + (hold - 1.5) h -->
    <fcs_function name="ladrc/m/hold-after-sec">
      <function> <product> <difference> <p> ladrc/m/hold-samples </p> <v> 1.5 </v> </difference> <p> ladrc/k/h </p> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/last-out-sec">  <!-- "sample -1" is outside: one period before engaging -->
      <function> <difference> <p> simulation/sim-time-sec </p> <p> ladrc/k/h </p> </difference> </function>
      <output> ladrc/m/last-out-loose-sec </output>
    </fcs_function>
    <fcs_function name="ladrc/m/reset-minus-one">
      <function> <v> -1 </v> </function>
      <output> ladrc/m/ct-sec </output> <output> ladrc/m/ct-loose-sec </output>
      <output> ladrc/m/diverged-sec </output>
    </fcs_function>
    <fcs_function name="ladrc/m/reset-never">
      <function> <v> 1e30 </v> </function>
      <output> ladrc/m/deadline-sec </output> <output> ladrc/m/deadline-loose-sec </output>
      <output> ladrc/m/deadline-min-sec </output> <output> ladrc/m/hi-deg </output>
    </fcs_function>
    <!-- min < x < max as |x - mid| < half (one read of x) -->
    <fcs_function name="ladrc/m/env/mach-mid">
      <function> <product> <v> 0.5 </v> <sum> <p> ladrc/m/env/mach-min </p> <p> ladrc/m/env/mach-max </p> </sum> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/env/mach-half">
      <function> <product> <v> 0.5 </v> <difference> <p> ladrc/m/env/mach-max </p> <p> ladrc/m/env/mach-min </p> </difference> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/env/altitude-mid-m">
      <function> <product> <v> 0.5 </v> <sum> <p> ladrc/m/env/altitude-min-m </p> <p> ladrc/m/env/altitude-max-m </p> </sum> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/env/altitude-half-m">
      <function> <product> <v> 0.5 </v> <difference> <p> ladrc/m/env/altitude-max-m </p> <p> ladrc/m/env/altitude-min-m </p> </difference> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/lo-deg">  <!-- outside both tolerances -->
      <function> <p> ladrc/m/tol-loose-deg </p> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/ratio-gate">  <!-- LADRC has no funnel: never -->
      <function> <ifthen> <p> ladrc/k/ppc </p> <v> 0 </v> <v> 1e30 </v> </ifthen> </function>
    </fcs_function>
  </channel>

  <!-- every sample: |e1| and the test for an event -->
  <channel name="ladrc-metrics-test" execute="ladrc/sample">
    <fcs_function name="ladrc/m/abs-e-deg">
      <function> <abs> <difference> <p> ladrc/cmd-deg </p> <p> ladrc/y-deg </p> </difference> </abs> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/event">
      <function>
        <or>
          <gt> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/hi-deg </p> </gt>
          <le> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/lo-deg </p> </le>
          <ge> <p> simulation/sim-time-sec </p> <p> ladrc/m/deadline-min-sec </p> </ge>
          <ge> <quotient> <p> ladrc/m/abs-e-deg </p> <p> ladrc/rho-deg </p> </quotient>
               <p> ladrc/m/ratio-gate </p> </ge>
          <not> <and>
            <lt> <abs> <p> ladrc/y-deg </p> </abs> <p> ladrc/m/env/theta-max-deg </p> </lt>
            <lt> <abs> <product> <p> velocities/q-rad_sec </p> <v> 57.29577951308232 </v> </product> </abs>
                 <p> ladrc/m/env/q-max-deg_sec </p> </lt>
            <lt> <abs> <p> aero/alpha-deg </p> </abs> <p> ladrc/m/env/alpha-max-deg </p> </lt>
            <lt> <abs> <difference> <p> velocities/mach </p> <p> ladrc/m/env/mach-mid </p> </difference> </abs>
                 <p> ladrc/m/env/mach-half </p> </lt>
            <lt> <abs> <difference> <p> position/h-sl-meters </p> <p> ladrc/m/env/altitude-mid-m </p> </difference> </abs>
                 <p> ladrc/m/env/altitude-half-m </p> </lt>
          </and> </not>
        </or>
      </function>
    </fcs_function>
  </channel>

  <channel name="ladrc-metrics-envelope" execute="ladrc/m/event">
    <fcs_function name="ladrc/m/diverging">  <!-- the first sample outside the envelope -->
      <function> <and> <lt> <p> ladrc/m/diverged-sec </p> <v> 0 </v> </lt> <not> <and>
            <lt> <abs> <p> ladrc/y-deg </p> </abs> <p> ladrc/m/env/theta-max-deg </p> </lt>
            <lt> <abs> <product> <p> velocities/q-rad_sec </p> <v> 57.29577951308232 </v> </product> </abs>
                 <p> ladrc/m/env/q-max-deg_sec </p> </lt>
            <lt> <abs> <p> aero/alpha-deg </p> </abs> <p> ladrc/m/env/alpha-max-deg </p> </lt>
            <lt> <abs> <difference> <p> velocities/mach </p> <p> ladrc/m/env/mach-mid </p> </difference> </abs>
                 <p> ladrc/m/env/mach-half </p> </lt>
            <lt> <abs> <difference> <p> position/h-sl-meters </p> <p> ladrc/m/env/altitude-mid-m </p> </difference> </abs>
                 <p> ladrc/m/env/altitude-half-m </p> </lt>
          </and> </not> </and> </function>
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
    <fcs_function name="ladrc/m/at-divergence/in-tight"> <function> <p> ladrc/m/in-tight </p> </function> </fcs_function>
    <fcs_function name="ladrc/m/at-divergence/in-loose"> <function> <p> ladrc/m/in-loose </p> </function> </fcs_function>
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

  <!-- every sample: the sums -->
  <channel name="ladrc-metrics" execute="ladrc/sample">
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
  </channel>

  <!-- an event: the CT trackers of both tolerances, the funnel ratio, the next test's bounds -->
  <channel name="ladrc-metrics-event" execute="ladrc/m/event">
    <!-- 1e-6 deg (CT): entering the tolerance, the last sample outside was the previous one and a
         hold starts (if CT is still open); leaving it, no hold is running -->
    <fcs_function name="ladrc/m/last-out-sec">
      <function> <ifthen> <and> <le> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/tol-deg </p> </le> <not> <p> ladrc/m/in-tight </p> </not> </and>
        <difference> <p> simulation/sim-time-sec </p> <p> ladrc/k/h </p> </difference> <p> ladrc/m/last-out-sec </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/deadline-sec">
      <function>
        <ifthen> <le> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/tol-deg </p> </le>
          <ifthen> <and> <not> <p> ladrc/m/in-tight </p> </not> <lt> <p> ladrc/m/ct-sec </p> <v> 0 </v> </lt> </and>
            <sum> <p> simulation/sim-time-sec </p> <p> ladrc/m/hold-after-sec </p> </sum>
            <p> ladrc/m/deadline-sec </p>
          </ifthen>
          <v> 1e30 </v>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/m/ct-sec">
      <function> <ifthen> <and> <lt> <p> ladrc/m/ct-sec </p> <v> 0 </v> </lt>
                                <ge> <p> simulation/sim-time-sec </p> <p> ladrc/m/deadline-sec </p> </ge> </and>
        <p> simulation/sim-time-sec </p> <p> ladrc/m/ct-sec </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/deadline-sec">  <!-- CT found: no more holds -->
      <function> <ifthen> <ge> <p> ladrc/m/ct-sec </p> <v> 0 </v> </ge> <v> 1e30 </v> <p> ladrc/m/deadline-sec </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/in-tight">
      <function> <le> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/tol-deg </p> </le> </function>
    </fcs_function>
    <!-- 1e-3 deg: entering the tolerance, the last sample outside was the previous one and a
         hold starts (if CT is still open); leaving it, no hold is running -->
    <fcs_function name="ladrc/m/last-out-loose-sec">
      <function> <ifthen> <and> <le> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/tol-loose-deg </p> </le> <not> <p> ladrc/m/in-loose </p> </not> </and>
        <difference> <p> simulation/sim-time-sec </p> <p> ladrc/k/h </p> </difference> <p> ladrc/m/last-out-loose-sec </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/deadline-loose-sec">
      <function>
        <ifthen> <le> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/tol-loose-deg </p> </le>
          <ifthen> <and> <not> <p> ladrc/m/in-loose </p> </not> <lt> <p> ladrc/m/ct-loose-sec </p> <v> 0 </v> </lt> </and>
            <sum> <p> simulation/sim-time-sec </p> <p> ladrc/m/hold-after-sec </p> </sum>
            <p> ladrc/m/deadline-loose-sec </p>
          </ifthen>
          <v> 1e30 </v>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/m/ct-loose-sec">
      <function> <ifthen> <and> <lt> <p> ladrc/m/ct-loose-sec </p> <v> 0 </v> </lt>
                                <ge> <p> simulation/sim-time-sec </p> <p> ladrc/m/deadline-loose-sec </p> </ge> </and>
        <p> simulation/sim-time-sec </p> <p> ladrc/m/ct-loose-sec </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/deadline-loose-sec">  <!-- CT found: no more holds -->
      <function> <ifthen> <ge> <p> ladrc/m/ct-loose-sec </p> <v> 0 </v> </ge> <v> 1e30 </v> <p> ladrc/m/deadline-loose-sec </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/in-loose">
      <function> <le> <p> ladrc/m/abs-e-deg </p> <p> ladrc/m/tol-loose-deg </p> </le> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/deadline-min-sec">
      <function> <min> <p> ladrc/m/deadline-sec </p> <p> ladrc/m/deadline-loose-sec </p> </min> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/lo-deg">  <!-- the zone |e1| is in: (lo, hi] -->
      <function> <ifthen> <p> ladrc/m/in-tight </p> <v> -1 </v>
        <ifthen> <p> ladrc/m/in-loose </p> <p> ladrc/m/tol-deg </p> <p> ladrc/m/tol-loose-deg </p> </ifthen> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/hi-deg">
      <function> <ifthen> <p> ladrc/m/in-tight </p> <p> ladrc/m/tol-deg </p>
        <ifthen> <p> ladrc/m/in-loose </p> <p> ladrc/m/tol-loose-deg </p> <v> 1e30 </v> </ifthen> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/max-e-over-rho">
      <function> <max> <p> ladrc/m/max-e-over-rho </p>
        <quotient> <p> ladrc/m/abs-e-deg </p> <p> ladrc/rho-deg </p> </quotient> </max> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/violations">
      <function> <sum> <p> ladrc/m/violations </p>
        <ge> <quotient> <p> ladrc/m/abs-e-deg </p> <p> ladrc/rho-deg </p> </quotient> <v> 1 </v> </ge> </sum> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/ratio-gate">  <!-- a new maximum, or a violation -->
      <function> <ifthen> <p> ladrc/k/ppc </p>
        <min> <p> ladrc/m/max-e-over-rho </p> <v> 1 </v> </min> <v> 1e30 </v> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/m/event"> <function> <v> 0 </v> </function> </fcs_function>
  </channel>
</system>
