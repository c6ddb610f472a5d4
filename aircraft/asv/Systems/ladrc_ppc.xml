<?xml version="1.0"?>
<!--
  LADRC / LADRC-PPC pitch-attitude controller as a JSBSim system (Ming & Wang 2020).

  The same law as the Python controllers of asv_jsbsim.control (leso.py, controllers.py),
  operation for operation, executed inside JSBSim's FCS: a third-order linear extended state
  observer (eqs. 10-11; exact zero-order-hold "current" observer or forward Euler), LADRC
  (eq. 51) or LADRC-PPC (eqs. 12-19: prescribed funnel rho(t), lambda = (x1c - z1)/rho,
  epsilon = atanh(lambda), u = (kp eps - kd z2 - z3)/b0), the lambda clamp, the funnel restart on
  a command step and the funnel yield when the fin saturates.

  HOST INTERFACE - the only aircraft-specific names in this file (asv-jsbsim's installer
  replaces them; by hand, replace every occurrence):
    attitude/theta-deg      measured pitch attitude (deg)
    fcs/elevator-pos-deg    the elevator that actually acted in the last frame, in the units of
                            the command (here deg; e.g. fcs/elevator-pos-norm for a stock aircraft)
    fcs/elevator-cmd-deg    where the command u is written (the host adds it to its pitch path,
                            e.g. fcs/elevator-cmd-norm, the pilot's stick)
  Include this system before the host's elevator channel so that u acts in the same frame.

  ENGAGE. Write ladrc/engage = 1 (after the host's trim; disengage before trimming again). In
  that frame the system captures its operating point, theta_op = measured theta and
  u_op = applied elevator, starts the LESO at z = (0, 0, 0), the funnel at rho0 and the sample
  clock at t = 0, and computes the first command. From then on, every frames-per-sample frames
  it reads y = theta - theta_op and the applied elevator minus u_op, and writes u (a deviation
  from u_op) to the host's command property. ladrc/engage = 0 stops it; it then writes nothing
  (the host keeps the last command).

  PARAMETERS (all properties; override them in the including element,
  <system file="ladrc_ppc"> <property value="..."> name </property> </system>, from a script or
  from the host, before engaging):
    ladrc/ppc                   1     1 = LADRC-PPC (eqs. 12-19), 0 = LADRC (eq. 51)
    ladrc/omega-o-rad_sec       40    observer bandwidth omega_o (eq. 11)
    ladrc/omega-c-rad_sec       10    controller bandwidth omega_c: kd = 2 omega_c
    ladrc/b0                    -53   control effectiveness b0 (deg/s^2 per unit of u, eq. 4)
    ladrc/leso-euler            0     0 = exact ZOH current observer, 1 = forward Euler of eq. 10
    ladrc/frames-per-sample     1     the controller samples every N JSBSim frames
    ladrc/h-sec                 0     sample period h (s); 0 = frames-per-sample * simulation/dt
    ladrc/rho0-deg              1.5   funnel start rho0 (eq. 14)
    ladrc/rho-inf-deg           0.05  funnel end rho_inf
    ladrc/kappa-per_sec         5     funnel decay rate kappa
    ladrc/kp-printed            0     0: kp = omega_c^2, 1: kp = rho_inf omega_c^2 (printed in 3.2)
    ladrc/clamp-margin          1e-6  |lambda| is clamped to 1 - margin before atanh (counted)
    ladrc/restart-on-step       1     a command jump > step-threshold restarts the funnel
    ladrc/step-threshold-deg    1e-9
    ladrc/widen-rho0            0     1: start (or restart) at max(rho0, |e|/0.9) instead of rho0
    ladrc/yield-on-saturation   1     funnel yield while the fin saturates (not in the paper)
    ladrc/yield-lambda          0.9   ... when |lambda| exceeds this
    ladrc/saturation-samples    1     ... after this many saturating commands in a row
    ladrc/limits-known          0     1 = the three limits below are the fin's (enables the yield)
    ladrc/u-min, ladrc/u-max          fin travel, absolute, units of the command
    ladrc/rate-max_sec                fin slew rate, units of the command per second
    ladrc/cmd-deg               0     x1c: the pitch command relative to theta_op (deg)
  OUTPUTS: ladrc/u (command deviation), ladrc/z1-deg, ladrc/z2-deg_sec, ladrc/z3-deg_sec2
  (LESO), ladrc/rho-deg, ladrc/lambda (before the clamp), ladrc/clamp-count,
  ladrc/yield-count, ladrc/funnel-outside-count (starts or restarts outside rho0 without
  widen-rho0; the funnel is then widened), ladrc/theta-op-deg, ladrc/u-op, ladrc/t0-sec
  (engage time: the controller's t = simulation/sim-time-sec - t0), ladrc/sample (nonzero,
  the frame number + 1, in the frames the controller samples; 0 otherwise).

  Arithmetic. Every expression repeats the Python one in the same order (JSBSim's sum,
  difference and product run left to right). pow and the LESO's exp are the C library's in
  both, so LADRC with the ZOH observer agrees with the Python controller to the bit; the Euler
  observer shares the ZOH update with its own gains (h b1, h b2, h b3: a rounding apart); the
  funnel's exp is NumPy's in Python, and atanh is 0.5 ln((1 + l)/(1 - l)) here (JSBSim has no
  atanh; the logarithm's absolute error near 1 is ~1e-16), so LADRC-PPC agrees to ~1e-14 deg
  (tests/test_inside.py).

  Cost. Per sample: the clock (2 components, also the engage edge), the LESO (8), the funnel
  (3: rho, lambda, the edge test) and the law (2). The saturation run, the yield test and the
  lambda clamp run only in samples where |lambda| exceeds min(yield-lambda, 1 - clamp-margin)
  ("near the edge"; with saturation-samples > 1 at every sample, since the run must be
  counted), the restart only when the command moved. Disengaged, it costs the clock's two
  components, each stopping at its first test.
-->
<system name="ladrc-ppc">
  <!-- declared without a value (0) so that a system loaded before this one may create them -->
  <property>               ladrc/engage </property>
  <property>               ladrc/cmd-deg </property>
  <property value="1">     ladrc/ppc </property>
  <property value="40">    ladrc/omega-o-rad_sec </property>
  <property value="10">    ladrc/omega-c-rad_sec </property>
  <property value="-53">   ladrc/b0 </property>
  <property value="0">     ladrc/leso-euler </property>
  <property value="1">     ladrc/frames-per-sample </property>
  <property value="0">     ladrc/h-sec </property>
  <property value="1.5">   ladrc/rho0-deg </property>
  <property value="0.05">  ladrc/rho-inf-deg </property>
  <property value="5">     ladrc/kappa-per_sec </property>
  <property value="0">     ladrc/kp-printed </property>
  <property value="1e-6">  ladrc/clamp-margin </property>
  <property value="1">     ladrc/restart-on-step </property>
  <property value="1e-9">  ladrc/step-threshold-deg </property>
  <property value="0">     ladrc/widen-rho0 </property>
  <property value="1">     ladrc/yield-on-saturation </property>
  <property value="0.9">   ladrc/yield-lambda </property>
  <property value="1">     ladrc/saturation-samples </property>
  <property value="0">     ladrc/limits-known </property>
  <property value="-1e30"> ladrc/u-min </property>
  <property value="1e30">  ladrc/u-max </property>
  <property value="1e30">  ladrc/rate-max_sec </property>

  <!-- state and outputs (declared so that they exist before the first frame) -->
  <property value="-10"> ladrc/next-frame </property>
  <property value="0"> ladrc/starting </property>
  <property value="0"> ladrc/sample </property>
  <property value="1"> ladrc/k/single </property>
  <property value="0"> ladrc/decimated </property>
  <property value="0"> ladrc/applied-sum </property>
  <property value="0"> ladrc/frame0 </property>
  <property value="0"> ladrc/t0-sec </property>
  <property value="0"> ladrc/bu </property>
  <property value="0"> ladrc/applied-mean </property>
  <property value="0"> ladrc/k/avg </property>
  <property value="0"> ladrc/theta-op-deg </property>
  <property value="0"> ladrc/u-op </property>
  <property value="0"> ladrc/z1-deg </property>
  <property value="0"> ladrc/z2-deg_sec </property>
  <property value="0"> ladrc/z3-deg_sec2 </property>
  <property value="0"> ladrc/y-deg </property>
  <property value="0"> ladrc/p1-deg </property>
  <property value="0"> ladrc/err-deg </property>
  <property value="0"> ladrc/cmd-prev-deg </property>
  <property value="0"> ladrc/moved </property>
  <property value="0"> ladrc/t-funnel-sec </property>
  <property value="1.5"> ladrc/rho0-now-deg </property>
  <property value="1.45"> ladrc/rho-span-deg </property>
  <property value="1.5"> ladrc/rho-deg </property>
  <property value="0"> ladrc/lambda </property>
  <property value="0"> ladrc/lambda-clamped </property>
  <property value="0"> ladrc/sat-run </property>
  <property value="0"> ladrc/yielding </property>
  <property value="0"> ladrc/edge </property>
  <property value="0"> ladrc/u </property>
  <property value="0"> ladrc/u-prev </property>
  <property value="0"> ladrc/clamp-count </property>
  <property value="0"> ladrc/yield-count </property>
  <property value="0"> ladrc/funnel-outside-count </property>

  <!-- h > 1 frame: mean of the applied elevator over the frames of a sample period (the plant
       was driven by each of them for one frame), as JSBSimPlant.step averages it -->
  <channel name="ladrc-decimate" execute="ladrc/decimated">
    <fcs_function name="ladrc/applied-sum">
      <function>
        <ifthen> <nq> <p> ladrc/sample </p> <v> 0 </v> </nq>  <!-- the last frame sampled: a new period -->
          <p> fcs/elevator-pos-deg </p>
          <sum> <p> ladrc/applied-sum </p> <p> fcs/elevator-pos-deg </p> </sum>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/applied-mean">
      <function> <quotient> <p> ladrc/applied-sum </p> <p> ladrc/frames-per-sample </p> </quotient> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/avg">  <!-- from the second sample on, the LESO gets the mean -->
      <function> <v> 1 </v> </function>
    </fcs_function>
  </channel>

  <!-- sample clock and engage edge (with one frame per sample, the only components that run
       while disengaged, and then only their first test). starting: engaged now but not in the previous frame, which set
       next-frame to this one. sample: nonzero (the frame number + 1) in the frames the
       controller samples, i.e. the engage frame and every frames-per-sample frames after it,
       0 otherwise; one frame per sample, it is also the next-frame of the following frame -->
  <channel name="ladrc-clock">
    <fcs_function name="ladrc/starting">
      <function>
        <and> <gt> <p> ladrc/engage </p> <v> 0.5 </v> </gt>
              <nq> <p> ladrc/next-frame </p> <p> simulation/frame </p> </nq> </and>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/sample">
      <function>
        <ifthen> <gt> <p> ladrc/engage </p> <v> 0.5 </v> </gt>
          <ifthen>
            <or>
              <p> ladrc/k/single </p>  <!-- one frame per sample (set when engaged) -->
              <p> ladrc/starting </p>
              <eq> <mod> <difference> <p> simulation/frame </p> <p> ladrc/frame0 </p> </difference>
                         <p> ladrc/frames-per-sample </p> </mod> <v> 0 </v> </eq>
            </or>
            <sum> <p> simulation/frame </p> <v> 1 </v> </sum>
            <v> 0 </v>
          </ifthen>
          <v> 0 </v>
        </ifthen>
      </function>
      <output> ladrc/next-frame </output>
    </fcs_function>
  </channel>

  <!-- engage frame: operating point, constants (as leso.py / controllers.py compute them),
       initial state -->
  <channel name="ladrc-start" execute="ladrc/starting">
    <fcs_function name="ladrc/frame0">
      <function> <p> simulation/frame </p> </function>
    </fcs_function>
    <fcs_function name="ladrc/t0-sec">  <!-- engage time: t = sim time - t0; the funnel starts -->
      <function> <p> simulation/sim-time-sec </p> </function>
      <output> ladrc/t-funnel-sec </output>
    </fcs_function>
    <fcs_function name="ladrc/theta-op-deg">
      <function> <p> attitude/theta-deg </p> </function>
    </fcs_function>
    <fcs_function name="ladrc/u-op">
      <function> <p> fcs/elevator-pos-deg </p> </function>
    </fcs_function>
    <fcs_function name="ladrc/decimated">
      <function> <gt> <p> ladrc/frames-per-sample </p> <v> 1.5 </v> </gt> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/single">
      <function> <lt> <p> ladrc/frames-per-sample </p> <v> 1.5 </v> </lt> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/h">
      <function>
        <ifthen> <gt> <p> ladrc/h-sec </p> <v> 0 </v> </gt>
          <p> ladrc/h-sec </p>
          <product> <p> ladrc/frames-per-sample </p> <p> simulation/dt </p> </product>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/k/ppc">
      <function> <gt> <p> ladrc/ppc </p> <v> 0.5 </v> </gt> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/euler">
      <function> <gt> <p> ladrc/leso-euler </p> <v> 0.5 </v> </gt> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/widen">
      <function> <gt> <p> ladrc/widen-rho0 </p> <v> 0.5 </v> </gt> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/restart">  <!-- restart on step, LADRC-PPC only -->
      <function> <and> <gt> <p> ladrc/restart-on-step </p> <v> 0.5 </v> </gt>
                       <gt> <p> ladrc/k/ppc </p> <v> 0.5 </v> </gt> </and> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/yield">  <!-- yield enabled, limits known, LADRC-PPC -->
      <function> <and> <gt> <p> ladrc/yield-on-saturation </p> <v> 0.5 </v> </gt>
                       <gt> <p> ladrc/limits-known </p> <v> 0.5 </v> </gt>
                       <gt> <p> ladrc/k/ppc </p> <v> 0.5 </v> </gt> </and> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/hh2">  <!-- 0.5 h h -->
      <function> <product> <v> 0.5 </v> <p> ladrc/k/h </p> <p> ladrc/k/h </p> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/beta">  <!-- exp(-omega_o h): the error poles of the ZOH LESO -->
      <function> <exp> <product> <v> -1 </v> <p> ladrc/omega-o-rad_sec </p> <p> ladrc/k/h </p> </product> </exp> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/l1">  <!-- 1 - beta^3 -->
      <function> <difference> <v> 1 </v> <pow> <p> ladrc/k/beta </p> <v> 3 </v> </pow> </difference> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/l2">  <!-- 1.5 (1 - beta)^2 (1 + beta) / h -->
      <function>
        <quotient>
          <product> <v> 1.5 </v>
            <pow> <difference> <v> 1 </v> <p> ladrc/k/beta </p> </difference> <v> 2 </v> </pow>
            <sum> <v> 1 </v> <p> ladrc/k/beta </p> </sum>
          </product>
          <p> ladrc/k/h </p>
        </quotient>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/k/l3">  <!-- (1 - beta)^3 / h^2 -->
      <function>
        <quotient>
          <pow> <difference> <v> 1 </v> <p> ladrc/k/beta </p> </difference> <v> 3 </v> </pow>
          <pow> <p> ladrc/k/h </p> <v> 2 </v> </pow>
        </quotient>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/k/b1">  <!-- Euler gains (eq. 11): 3 wo, 3 wo^2, wo^3 -->
      <function> <product> <v> 3 </v> <p> ladrc/omega-o-rad_sec </p> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/b2">
      <function> <product> <v> 3 </v> <pow> <p> ladrc/omega-o-rad_sec </p> <v> 2 </v> </pow> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/b3">
      <function> <pow> <p> ladrc/omega-o-rad_sec </p> <v> 3 </v> </pow> </function>
    </fcs_function>
    <!-- one LESO update for both (leso.py LESO.update): p1 = z1 + h z2 + H2 (z3 + b0 ua),
         z1 = p1 + L1 e, z2 = z2 + h (z3 + b0 ua) + L2 e, z3 = z3 + L3 e, with e = y - p1 and
         (H2, L1, L2, L3) = (h h / 2, l1, l2, l3) for ZOH, e = y[k-1] - z1 and
         (0, h b1, h b2, h b3) for Euler -->
    <fcs_function name="ladrc/k/H2">
      <function> <ifthen> <p> ladrc/k/euler </p> <v> 0 </v> <p> ladrc/k/hh2 </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/L1">
      <function> <ifthen> <p> ladrc/k/euler </p> <product> <p> ladrc/k/h </p> <p> ladrc/k/b1 </p> </product>
                   <p> ladrc/k/l1 </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/L2">
      <function> <ifthen> <p> ladrc/k/euler </p> <product> <p> ladrc/k/h </p> <p> ladrc/k/b2 </p> </product>
                   <p> ladrc/k/l2 </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/L3">
      <function> <ifthen> <p> ladrc/k/euler </p> <product> <p> ladrc/k/h </p> <p> ladrc/k/b3 </p> </product>
                   <p> ladrc/k/l3 </p> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/kp">  <!-- omega_c^2 or rho_inf omega_c^2 -->
      <function>
        <ifthen> <gt> <p> ladrc/kp-printed </p> <v> 0.5 </v> </gt>
          <product> <p> ladrc/rho-inf-deg </p> <pow> <p> ladrc/omega-c-rad_sec </p> <v> 2 </v> </pow> </product>
          <pow> <p> ladrc/omega-c-rad_sec </p> <v> 2 </v> </pow>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/k/kd">
      <function> <product> <v> 2 </v> <p> ladrc/omega-c-rad_sec </p> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/minus-kappa">
      <function> <product> <v> -1 </v> <p> ladrc/kappa-per_sec </p> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/rho0-inside">  <!-- |e| below rho0 (1 - margin) is inside -->
      <function> <product> <p> ladrc/rho0-deg </p> <difference> <v> 1 </v> <p> ladrc/clamp-margin </p> </difference> </product> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/lambda-max">  <!-- 1 - clamp margin -->
      <function> <difference> <v> 1 </v> <p> ladrc/clamp-margin </p> </difference> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/sat-multi">
      <function> <and> <p> ladrc/k/yield </p> <gt> <p> ladrc/saturation-samples </p> <v> 1.5 </v> </gt> </and> </function>
    </fcs_function>
    <!-- the funnel edge: |lambda| beyond this may be clamped or yield (LADRC-PPC only); with
         saturation-samples > 1 the saturation run is counted at every sample -->
    <fcs_function name="ladrc/k/edge">
      <function>
        <ifthen> <p> ladrc/k/ppc </p>
          <ifthen> <p> ladrc/k/sat-multi </p> <v> -1 </v>  <!-- every sample -->
            <min> <p> ladrc/yield-lambda </p> <p> ladrc/k/lambda-max </p> </min> </ifthen>
          <v> 1e30 </v>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/k/u-min">  <!-- fin limits in u (relative to u_op) -->
      <function> <difference> <p> ladrc/u-min </p> <p> ladrc/u-op </p> </difference> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/u-max">
      <function> <difference> <p> ladrc/u-max </p> <p> ladrc/u-op </p> </difference> </function>
    </fcs_function>
    <fcs_function name="ladrc/k/du-max">  <!-- rate h (1 + 1e-9): largest step per sample -->
      <function> <product> <p> ladrc/rate-max_sec </p> <p> ladrc/k/h </p> <v> 1.000000001 </v> </product> </function>
    </fcs_function>
    <!-- initial funnel (controllers.py _check_inside): e0 = |x1c - 0| -->
    <fcs_function name="ladrc/funnel-outside-count">
      <function>
        <sum> <v> 0 </v>
          <and> <lt> <p> ladrc/k/widen </p> <v> 0.5 </v> </lt>
                <ge> <abs> <p> ladrc/cmd-deg </p> </abs>
                     <product> <p> ladrc/rho0-deg </p> <difference> <v> 1 </v> <p> ladrc/clamp-margin </p> </difference> </product> </ge> </and>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/rho0-now-deg">
      <function>
        <ifthen>
          <or> <gt> <p> ladrc/k/widen </p> <v> 0.5 </v> </gt> <gt> <p> ladrc/funnel-outside-count </p> <v> 0.5 </v> </gt> </or>
          <max> <p> ladrc/rho0-deg </p> <quotient> <abs> <p> ladrc/cmd-deg </p> </abs> <v> 0.9 </v> </quotient> </max>
          <p> ladrc/rho0-deg </p>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/rho-span-deg">  <!-- rho0 - rho_inf of the current funnel -->
      <function> <difference> <p> ladrc/rho0-now-deg </p> <p> ladrc/rho-inf-deg </p> </difference> </function>
    </fcs_function>
    <fcs_function name="ladrc/state-zero">
      <function> <v> 0 </v> </function>
      <output> ladrc/z1-deg </output> <output> ladrc/z2-deg_sec </output>
      <output> ladrc/z3-deg_sec2 </output> <output> ladrc/y-deg </output>
      <output> ladrc/u </output>
      <output> ladrc/u-prev </output> <output> ladrc/sat-run </output>
      <output> ladrc/clamp-count </output> <output> ladrc/yield-count </output>
      <output> ladrc/k/avg </output> <output> ladrc/edge </output>
    </fcs_function>
    <fcs_function name="ladrc/cmd-prev-deg">
      <function> <p> ladrc/cmd-deg </p> </function>
    </fcs_function>
  </channel>

  <!-- h > 1 frame: the engage edge needs next-frame in every engaged frame -->
  <channel name="ladrc-decimate-gate" execute="ladrc/decimated">
    <fcs_function name="ladrc/next-frame">
      <function>
        <ifthen> <gt> <p> ladrc/engage </p> <v> 0.5 </v> </gt>
          <sum> <p> simulation/frame </p> <v> 1 </v> </sum> <v> -10 </v>
        </ifthen>
      </function>
    </fcs_function>
  </channel>

  <!-- ===== every sample: LESO (leso.py LESO.update) ===== -->
  <channel name="ladrc-leso" execute="ladrc/sample">
    <fcs_function name="ladrc/bu">  <!-- b0 ua, ua = applied - u_op (mean over the period) -->
      <function>
        <product> <p> ladrc/b0 </p>
          <difference> <ifthen> <p> ladrc/k/avg </p> <p> ladrc/applied-mean </p> <p> fcs/elevator-pos-deg </p> </ifthen>
                       <p> ladrc/u-op </p> </difference>
        </product>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/p1-deg">  <!-- ZOH predict: z1 + h z2 + 0.5 h h (z3 + b0 ua); Euler z1 + h z2 -->
      <function>
        <sum> <p> ladrc/z1-deg </p>
              <product> <p> ladrc/k/h </p> <p> ladrc/z2-deg_sec </p> </product>
              <product> <p> ladrc/k/H2 </p> <sum> <p> ladrc/z3-deg_sec2 </p> <p> ladrc/bu </p> </sum> </product>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/err-deg">  <!-- ZOH y - p1; Euler y[k-1] - z1 (ladrc/y-deg not yet updated) -->
      <function>
        <ifthen> <p> ladrc/k/euler </p>
          <difference> <p> ladrc/y-deg </p> <p> ladrc/z1-deg </p> </difference>
          <difference> <p> attitude/theta-deg </p> <p> ladrc/theta-op-deg </p> <p> ladrc/p1-deg </p> </difference>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/z1-deg">
      <function> <sum> <p> ladrc/p1-deg </p> <product> <p> ladrc/k/L1 </p> <p> ladrc/err-deg </p> </product> </sum> </function>
    </fcs_function>
    <fcs_function name="ladrc/z2-deg_sec">
      <function>
        <sum> <p> ladrc/z2-deg_sec </p>
              <product> <p> ladrc/k/h </p> <sum> <p> ladrc/z3-deg_sec2 </p> <p> ladrc/bu </p> </sum> </product>
              <product> <p> ladrc/k/L2 </p> <p> ladrc/err-deg </p> </product> </sum>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/z3-deg_sec2">
      <function> <sum> <p> ladrc/z3-deg_sec2 </p> <product> <p> ladrc/k/L3 </p> <p> ladrc/err-deg </p> </product> </sum> </function>
    </fcs_function>
    <fcs_function name="ladrc/y-deg">  <!-- x1 = theta - theta_op at this sample -->
      <function> <difference> <p> attitude/theta-deg </p> <p> ladrc/theta-op-deg </p> </difference> </function>
    </fcs_function>
    <fcs_function name="ladrc/moved">  <!-- the command changed (LADRC-PPC with restart on step) -->
      <function> <and> <p> ladrc/k/restart </p> <nq> <p> ladrc/cmd-deg </p> <p> ladrc/cmd-prev-deg </p> </nq> </and> </function>
    </fcs_function>
  </channel>

  <!-- funnel restart at a command jump (controllers.py _maybe_restart) -->
  <channel name="ladrc-restart" execute="ladrc/moved">
    <fcs_function name="ladrc/funnel-outside-count">
      <function>
        <sum> <p> ladrc/funnel-outside-count </p>
          <and>
            <gt> <abs> <difference> <p> ladrc/cmd-deg </p> <p> ladrc/cmd-prev-deg </p> </difference> </abs>
                 <p> ladrc/step-threshold-deg </p> </gt>
            <not> <p> ladrc/k/widen </p> </not>
            <ge> <abs> <difference> <p> ladrc/cmd-deg </p> <p> ladrc/z1-deg </p> </difference> </abs>
                 <p> ladrc/k/rho0-inside </p> </ge>
          </and>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/rho0-now-deg">
      <function>
        <ifthen>
          <gt> <abs> <difference> <p> ladrc/cmd-deg </p> <p> ladrc/cmd-prev-deg </p> </difference> </abs>
               <p> ladrc/step-threshold-deg </p> </gt>
          <ifthen>
            <or> <p> ladrc/k/widen </p>
                 <ge> <abs> <difference> <p> ladrc/cmd-deg </p> <p> ladrc/z1-deg </p> </difference> </abs>
                      <p> ladrc/k/rho0-inside </p> </ge> </or>
            <max> <p> ladrc/rho0-deg </p>
                  <quotient> <abs> <difference> <p> ladrc/cmd-deg </p> <p> ladrc/z1-deg </p> </difference> </abs> <v> 0.9 </v> </quotient> </max>
            <p> ladrc/rho0-deg </p>
          </ifthen>
          <p> ladrc/rho0-now-deg </p>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/rho-span-deg">  <!-- rho0 - rho_inf of the current funnel -->
      <function> <difference> <p> ladrc/rho0-now-deg </p> <p> ladrc/rho-inf-deg </p> </difference> </function>
    </fcs_function>
    <fcs_function name="ladrc/t-funnel-sec">
      <function>
        <ifthen>
          <gt> <abs> <difference> <p> ladrc/cmd-deg </p> <p> ladrc/cmd-prev-deg </p> </difference> </abs>
               <p> ladrc/step-threshold-deg </p> </gt>
          <p> simulation/sim-time-sec </p> <p> ladrc/t-funnel-sec </p>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/cmd-prev-deg">
      <function> <p> ladrc/cmd-deg </p> </function>
    </fcs_function>
    <fcs_function name="ladrc/moved">  <!-- done: off until the next sample sets it -->
      <function> <v> 0 </v> </function>
    </fcs_function>
  </channel>

  <!-- ===== every sample: funnel and normalised error (eqs. 12-14) ===== -->
  <channel name="ladrc-funnel" execute="ladrc/sample">
    <fcs_function name="ladrc/rho-deg">  <!-- (rho0 - rho_inf) exp(-kappa (t - t_f)) + rho_inf -->
      <function>
        <sum>
          <product>
            <p> ladrc/rho-span-deg </p>
            <exp> <product> <p> ladrc/k/minus-kappa </p>
                            <difference> <p> simulation/sim-time-sec </p> <p> ladrc/t-funnel-sec </p> </difference> </product> </exp>
          </product>
          <p> ladrc/rho-inf-deg </p>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/lambda">
      <function> <quotient> <difference> <p> ladrc/cmd-deg </p> <p> ladrc/z1-deg </p> </difference>
                            <p> ladrc/rho-deg </p> </quotient> </function>
      <output> ladrc/lambda-clamped </output>  <!-- inside the edge: no clamp -->
    </fcs_function>
    <fcs_function name="ladrc/edge">  <!-- near the funnel's edge: a clamp or a yield may be due -->
      <function> <gt> <abs> <p> ladrc/lambda </p> </abs> <p> ladrc/k/edge </p> </gt> </function>
    </fcs_function>
  </channel>

  <!-- near the edge: consecutive samples whose last command was beyond the fin's travel or
       slew rate (with saturation-samples = 1 only the last command counts, so the run need not
       be counted elsewhere) and the yield test -->
  <channel name="ladrc-edge" execute="ladrc/edge">
    <fcs_function name="ladrc/sat-run">
      <function>
        <ifthen>
          <and> <p> ladrc/k/yield </p>
            <or> <lt> <p> ladrc/u </p> <p> ladrc/k/u-min </p> </lt>
                 <gt> <p> ladrc/u </p> <p> ladrc/k/u-max </p> </gt>
                 <gt> <abs> <difference> <p> ladrc/u </p> <p> ladrc/u-prev </p> </difference> </abs>
                      <p> ladrc/k/du-max </p> </gt> </or> </and>
          <sum> <p> ladrc/sat-run </p> <v> 1 </v> </sum>
          <v> 0 </v>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ladrc/yielding">
      <function>
        <and> <ge> <p> ladrc/sat-run </p> <p> ladrc/saturation-samples </p> </ge>
              <gt> <abs> <p> ladrc/lambda </p> </abs> <p> ladrc/yield-lambda </p> </gt> </and>
      </function>
    </fcs_function>
  </channel>

  <!-- funnel yield (controllers.py _maybe_yield): restart at rho0' = |x1c - z1| / lambda_y -->
  <channel name="ladrc-yield" execute="ladrc/yielding">
    <fcs_function name="ladrc/yield-count">
      <function> <sum> <p> ladrc/yield-count </p> <v> 1 </v> </sum> </function>
    </fcs_function>
    <fcs_function name="ladrc/t-funnel-sec">
      <function> <p> simulation/sim-time-sec </p> </function>
    </fcs_function>
    <fcs_function name="ladrc/rho0-now-deg">
      <function> <quotient> <abs> <difference> <p> ladrc/cmd-deg </p> <p> ladrc/z1-deg </p> </difference> </abs>
                            <p> ladrc/yield-lambda </p> </quotient> </function>
      <output> ladrc/rho-deg </output>
    </fcs_function>
    <fcs_function name="ladrc/rho-span-deg">  <!-- rho0 - rho_inf of the current funnel -->
      <function> <difference> <p> ladrc/rho0-now-deg </p> <p> ladrc/rho-inf-deg </p> </difference> </function>
    </fcs_function>
    <fcs_function name="ladrc/lambda">
      <function> <ifthen> <gt> <p> ladrc/lambda </p> <v> 0 </v> </gt>
                   <p> ladrc/yield-lambda </p>
                   <product> <v> -1 </v> <p> ladrc/yield-lambda </p> </product> </ifthen> </function>
    </fcs_function>
    <fcs_function name="ladrc/yielding">  <!-- done: off until the next sample sets it -->
      <function> <v> 0 </v> </function>
    </fcs_function>
  </channel>

  <!-- near the edge (after a yield): the lambda clamp, counted -->
  <channel name="ladrc-clamp" execute="ladrc/edge">
    <fcs_function name="ladrc/lambda-clamped">
      <function> <p> ladrc/lambda </p> </function>
      <clipto> <min> -ladrc/k/lambda-max </min> <max> ladrc/k/lambda-max </max> </clipto>
    </fcs_function>
    <fcs_function name="ladrc/clamp-count">
      <function> <sum> <p> ladrc/clamp-count </p>
        <gt> <abs> <p> ladrc/lambda </p> </abs> <p> ladrc/k/lambda-max </p> </gt> </sum> </function>
    </fcs_function>
    <fcs_function name="ladrc/edge">  <!-- done: off until the next sample sets it -->
      <function> <v> 0 </v> </function>
    </fcs_function>
  </channel>

  <!-- ===== every sample: control law (eqs. 15, 19, 51) ===== -->
  <channel name="ladrc-law" execute="ladrc/sample">
    <fcs_function name="ladrc/u-prev">
      <function> <p> ladrc/u </p> </function>
    </fcs_function>
    <!-- u = (kp g - kd z2 - z3) / b0, g = atanh(lambda) = 0.5 ln((1 + l)/(1 - l)) (PPC) or
         x1c - z1 (LADRC) -->
    <fcs_function name="ladrc/u">
      <function>
        <quotient>
          <difference>
            <product> <p> ladrc/k/kp </p>
              <ifthen> <p> ladrc/k/ppc </p>
                <product> <v> 0.5 </v>
                  <ln> <quotient> <sum> <v> 1 </v> <p> ladrc/lambda-clamped </p> </sum>
                                  <difference> <v> 1 </v> <p> ladrc/lambda-clamped </p> </difference> </quotient> </ln>
                </product>
                <difference> <p> ladrc/cmd-deg </p> <p> ladrc/z1-deg </p> </difference>
              </ifthen>
            </product>
            <product> <p> ladrc/k/kd </p> <p> ladrc/z2-deg_sec </p> </product>
            <p> ladrc/z3-deg_sec2 </p>
          </difference>
          <p> ladrc/b0 </p>
        </quotient>
      </function>
      <output> fcs/elevator-cmd-deg </output>
    </fcs_function>
  </channel>
</system>
