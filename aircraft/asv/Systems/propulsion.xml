<?xml version="1.0"?>
<!--
  Thrust of the ASV: throttle position times maximum thrust, applied as the external force
  "thrust" (body x, through the CG; see asv.xml).  Computed here, in the FCS, so that the
  external forces (which run after the aerodynamics) can also use it in the same frame.
-->
<system name="propulsion">
  <channel name="thrust">
    <fcs_function name="asv/propulsion/thrust-lbs">
      <function>
        <product>
          <property> fcs/throttle-pos-norm[0] </property>
          <property> asv/propulsion/max-thrust-N </property>
          <value> 0.2248089431 </value>  <!-- lbf per N -->
        </product>
      </function>
    </fcs_function>
  </channel>
</system>
