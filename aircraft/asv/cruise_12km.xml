<?xml version="1.0"?>
<!--
  Cruise condition of the paper, sect. 4.2: H = 12 km, V = 1000 m/s, level (flight-path angle 0).
  Altitude is geometric, above sea level; latitude/longitude 0, heading north.
  The trim request makes the stock jsbsim CLI trim (longitudinal) after loading this file;
  the Python API (asv_jsbsim.plants.jsbsim.fdm.set_cruise_ic) reads the altitude and speed from here and
  trims explicitly.
-->
<initialize name="cruise_12km">
  <latitude unit="DEG"> 0.0 </latitude>
  <longitude unit="DEG"> 0.0 </longitude>
  <altitudeMSL unit="M"> 12000.0 </altitudeMSL>
  <vt unit="M/S"> 1000.0 </vt>
  <gamma unit="DEG"> 0.0 </gamma>
  <psi unit="DEG"> 0.0 </psi>
  <phi unit="DEG"> 0.0 </phi>
  <beta unit="DEG"> 0.0 </beta>
  <running> -1 </running>
  <trim> longitudinal </trim>
</initialize>
