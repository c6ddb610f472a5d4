<?xml version="1.0"?>
<!--
  Speed hold: PI on true-airspeed error -> throttle, idle until asv/speed-hold/engage = 1.

    throttle = throttle-trim + kp e + integral(ki e),   e = target - V   (ft/s)

  While disengaged, target-fps and throttle-trim track the current airspeed and throttle
  command (so engaging is bumpless and needs no reference from outside); from the frame the hold
  is engaged they are frozen and may then be changed (e.g. a speed step).  The integrator is
  reset (trigger < 0) whenever the hold is disengaged, so it cannot integrate during run_ic()
  or trim; the output channel executes only when engaged, so the throttle set by the trimmer is
  left alone otherwise.  Python's trim() also sets target-fps and throttle-trim explicitly.
  Gains [ours]: dV/dt per unit throttle = 80 kN / 2000 kg = 131 ft/s^2; kp = 0.006 /fps and
  ki = 0.0019 /ft give s^2 + 0.79 s + 0.25: wn = 0.5 rad/s, zeta = 0.79.
-->
<system name="speed-hold">
  <property value="0">      asv/speed-hold/engage </property>
  <property value="0.006">  asv/speed-hold/kp-per-fps </property>
  <property value="0.0019"> asv/speed-hold/ki-per-ft </property>

  <channel name="speed-hold-integral">
    <!-- track while disengaged, hold (self) while engaged -->
    <switch name="asv/speed-hold/target-fps">
      <default value="velocities/vt-fps"/>
      <test value="asv/speed-hold/target-fps"> asv/speed-hold/engage GT 0.5 </test>
    </switch>
    <switch name="asv/speed-hold/throttle-trim">
      <default value="fcs/throttle-cmd-norm[0]"/>
      <test value="asv/speed-hold/throttle-trim"> asv/speed-hold/engage GT 0.5 </test>
    </switch>
    <fcs_function name="asv/speed-hold/dv-fps">
      <function>
        <difference>
          <property> asv/speed-hold/target-fps </property> <property> velocities/vt-fps </property>
        </difference>
      </function>
    </fcs_function>
    <fcs_function name="asv/speed-hold/ki-dv">
      <function>
        <product> <property> asv/speed-hold/ki-per-ft </property> <property> asv/speed-hold/dv-fps </property> </product>
      </function>
    </fcs_function>
    <!-- 0 = integrate (engaged), -1 = reset (disengaged) -->
    <fcs_function name="asv/speed-hold/trigger">
      <function> <difference> <property> asv/speed-hold/engage </property> <value> 1 </value> </difference> </function>
    </fcs_function>
    <integrator name="asv/speed-hold/integral">
      <input> asv/speed-hold/ki-dv </input>
      <c1 type="rect"> 1 </c1>
      <trigger> asv/speed-hold/trigger </trigger>
    </integrator>
  </channel>

  <channel name="speed-hold-output" execute="asv/speed-hold/engage">
    <fcs_function name="asv/speed-hold/throttle-cmd">
      <function>
        <sum>
          <property> asv/speed-hold/throttle-trim </property>
          <product> <property> asv/speed-hold/kp-per-fps </property> <property> asv/speed-hold/dv-fps </property> </product>
          <property> asv/speed-hold/integral </property>
        </sum>
      </function>
      <clipto> <min> 0 </min> <max> 1 </max> </clipto>
      <output> fcs/throttle-cmd-norm[0] </output>
    </fcs_function>
  </channel>
</system>
