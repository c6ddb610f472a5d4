<?xml version="1.0"?>
<!--
  Stock-CLI check of the ASV: 10 s of trimmed, hands-off cruise at 12 km / 1000 m/s.
    jsbsim (root .) (script scripts/asv_cruise.xml), i.e. with the double-dash options
    of the stock CLI; see aircraft/README.md.
  The reset file requests a longitudinal trim; the event at t = 0 engages the speed hold, which
  latches the trimmed airspeed and throttle as its reference.
-->
<runscript name="asv cruise 12 km">
  <description>ASV trimmed cruise, 10 s open loop in pitch (speed hold engaged)</description>
  <use aircraft="asv" initialize="cruise_12km"/>
  <run start="0.0" end="10.0" dt="0.001">
    <event name="engage speed hold">
      <condition> simulation/sim-time-sec ge 0.0 </condition>
      <set name="asv/speed-hold/engage" value="1"/>
      <notify>
        <property caption="alpha (deg)   "> aero/alpha-deg </property>
        <property caption="elevator (deg)"> fcs/elevator-pos-deg </property>
        <property caption="throttle      "> fcs/throttle-pos-norm[0] </property>
      </notify>
    </event>
    <event name="report">
      <condition> simulation/sim-time-sec ge 9.9995 </condition>
      <notify>
        <property caption="theta (deg)   "> attitude/theta-deg </property>
        <property caption="alpha (deg)   "> aero/alpha-deg </property>
        <property caption="q (rad/s)     "> velocities/q-rad_sec </property>
        <property caption="V (ft/s)      "> velocities/vt-fps </property>
        <property caption="h (m)         "> position/h-sl-meters </property>
      </notify>
    </event>
  </run>
</runscript>
