<?xml version="1.0"?>
<!--
  Elevator (pitch fin) path of the ASV, degrees throughout.

    total command = fcs/elevator-cmd-deg                      (deviation written by Python)
                  + 20 deg * (fcs/elevator-cmd-norm + fcs/pitch-trim-cmd-norm)
                                                              (the trimmer's and linearisation's path)
    fin servo     = first-order lag c/(s+c), rate limit, position limit  -> fcs/elevator-actuator-deg
    elevator      = servo output, or (asv/ablation/ideal-actuator = 1) the total command clipped to
                    the same position limit, i.e. no lag and no rate limit but the same travel
                                                              -> fcs/elevator-pos-deg

  fcs/elevator-actuator/saturated is the servo's own flag (the servo keeps running in parallel
  when the ideal path is selected).  Lag, rate limit and travel are properties (JSBSim's actuator
  accepts properties for all three).  The lag coefficients are recomputed when the lag property
  changes, but the filter assumes it constant: change it only between runs.
-->
<system name="elevator">
  <!-- [ours] deviation command, deg (added to the trim elevator), written by Python or by the
       ladrc-ppc system; declared without a value, since that system (loaded first) creates it -->
  <property>               fcs/elevator-cmd-deg </property>
  <!-- [ours] normalised command -> deg: full stick = full travel -->
  <property value="20.0">  fcs/elevator-norm-to-deg </property>
  <!-- [ours] fin servo bandwidth 150 rad/s (~24 Hz), first-order lag c/(s+c) -->
  <property value="150.0"> fcs/elevator-lag-rad_sec </property>
  <!-- [ours] fin servo rate limit, deg/s -->
  <property value="300.0"> fcs/elevator-rate-limit-deg_sec </property>
  <!-- [ours] fin travel +/- 20 deg -->
  <property value="20.0">  fcs/elevator-limit-deg </property>
  <!-- 1 = ideal actuator (no lag, no rate limit; travel limit kept) -->
  <property value="0">     asv/ablation/ideal-actuator </property>

  <channel name="elevator">
    <fcs_function name="fcs/elevator-cmd-from-norm-deg">
      <function>
        <product>
          <property> fcs/elevator-norm-to-deg </property>
          <sum> <property> fcs/elevator-cmd-norm </property> <property> fcs/pitch-trim-cmd-norm </property> </sum>
        </product>
      </function>
    </fcs_function>

    <summer name="fcs/elevator-cmd-total-deg">
      <input> fcs/elevator-cmd-deg </input>
      <input> fcs/elevator-cmd-from-norm-deg </input>
    </summer>

    <actuator name="fcs/elevator-actuator">
      <input> fcs/elevator-cmd-total-deg </input>
      <lag> fcs/elevator-lag-rad_sec </lag>
      <rate_limit> fcs/elevator-rate-limit-deg_sec </rate_limit>
      <clipto> <min> -fcs/elevator-limit-deg </min> <max> fcs/elevator-limit-deg </max> </clipto>
      <output> fcs/elevator-actuator-deg </output>
    </actuator>

    <fcs_function name="fcs/elevator-ideal-deg">
      <function> <property> fcs/elevator-cmd-total-deg </property> </function>
      <clipto> <min> -fcs/elevator-limit-deg </min> <max> fcs/elevator-limit-deg </max> </clipto>
    </fcs_function>

    <switch name="fcs/elevator-select">
      <default value="fcs/elevator-actuator-deg"/>
      <test logic="AND" value="fcs/elevator-ideal-deg">
        asv/ablation/ideal-actuator GT 0.5
      </test>
      <output> fcs/elevator-pos-deg </output>
    </switch>
  </channel>
</system>
