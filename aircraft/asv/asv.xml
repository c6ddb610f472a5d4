<?xml version="1.0"?>
<!--
  ASV: generic BrahMos-class air-breathing supersonic cruise vehicle (wing-body), in-air only.

  Provenance of every number is marked:
    [paper] Ming & Wang 2020 (shared/paper/000_54a22579701cde66.txt), eq. (2) and sect. 4.2;
    [ours]  chosen by this project so that the paper's pitch model sits in a plausible 6-DOF
            vehicle.  Nothing here is data of a real vehicle.

  Reference quantities follow the Chinese convention m_z = Mz / (qbar S L): S = body
  cross-section, L = body length (pitch reference length).  With these references the paper's
  coefficient magnitudes (m_alpha = -0.018 /deg) are plausible for an 8 m missile.

  Units: unit="..." attributes are converted by JSBSim to its internal imperial units; all
  functions below are evaluated in those units (ft, slug, lbf, psf, slug*ft2, deg where the
  property name says so).

  Perturbation hooks (asv/scale/*, asv/disturbance/*) and ablation switches (asv/ablation/*)
  default to the neutral value, i.e. the plain aircraft is the full physics.
  There is deliberately no <output> element (parallel runs must not collide on files).
-->
<fdm_config name="asv" version="2.0" release="ALPHA">
  <fileheader>
    <author>asv-jsbsim project</author>
    <description>Generic Mach 3 / 12 km air-breathing cruise vehicle carrying the pitch model
      of Ming and Wang (2020), eq. (2)</description>
    <note>All lengths, masses and coefficients other than eq. (2) are project assumptions.</note>
  </fileheader>

  <metrics>
    <!-- [ours] S = pi d^2 / 4 with d = 0.6 m: body cross-section is the force reference area -->
    <wingarea unit="M2"> 0.28274334 </wingarea>
    <!-- [ours] lateral reference length = body diameter d (no wing span is modelled) -->
    <wingspan unit="M"> 0.6 </wingspan>
    <!-- [ours] L = body length 8 m: pitch (and yaw) reference length, m_z = Mz/(qbar S L) -->
    <chord unit="M"> 8.0 </chord>
    <!-- [paper] the moment of eq. (2) is about the CG, so the aero reference point is the CG -->
    <location name="AERORP" unit="M"> <x> 4.0 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0.5 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="VRP" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
  </metrics>

  <mass_balance>
    <!-- Inertias are given in SLUG*FT2, converted with the exact factor
         1 slug ft^2 = 1.3558179483 kg m^2: JSBSim's KG*M2 factor (1/1.35594) is 9e-5 off,
         which would make the 6-DOF pitch inertia differ from the reduced model's Jz. -->
    <!-- [ours] Ixx = m d^2 / 8 = 90 kg m^2 (solid cylinder about its axis) -->
    <ixx unit="SLUG*FT2"> 66.380593435 </ixx>
    <!-- [ours] Iyy = Jz = m (0.323 L)^2 = 13333.333 kg m^2: radius of gyration 0.323 L, a little
         above a uniform rod's 0.289 L (warhead forward, engine aft). It sets the lumped
         q̄SL/Jz = 26.5 1/s^2 that docs/parameters.md calibrates against Table 1. The paper's Jz -->
    <iyy unit="SLUG*FT2"> 9834.1619903 </iyy>
    <!-- [ours] Izz = Iyy (axisymmetric body) -->
    <izz unit="SLUG*FT2"> 9834.1619903 </izz>
    <!-- [ours] 2000 kg: BrahMos-class cruise mass without booster -->
    <emptywt unit="KG"> 2000.0 </emptywt>
    <!-- [ours] CG at mid-body -->
    <location name="CG" unit="M"> <x> 4.0 </x> <y> 0 </y> <z> 0 </z> </location>
  </mass_balance>

  <!-- Required element; empty for an in-air-only vehicle (no contact points). -->
  <ground_reactions/>

  <!-- [ours] Placeholder engine: a 0 W electric engine with a direct thruster produces no
       thrust.  It exists only so that fcs/throttle-cmd-norm[0] exists (the trimmer trims udot
       with the throttle) and so that FGLinearization, which dereferences engine 0, works.
       The real thrust is the external force "thrust" below. -->
  <propulsion>
    <engine name="throttle-holder">
      <electric_engine name="none"> <power unit="WATTS"> 0 </power> </electric_engine>
      <thruster name="direct">
        <direct name="direct"/>
        <location unit="M"> <x> 4.0 </x> <y> 0 </y> <z> 0 </z> </location>
        <orient unit="DEG"> <pitch> 0 </pitch> <roll> 0 </roll> <yaw> 0 </yaw> </orient>
      </thruster>
    </engine>
  </propulsion>

  <!-- Speed hold (PI on true airspeed -> throttle), idle until asv/speed-hold/engage = 1. -->
  <system file="speed_hold"/>

  <!-- Thrust magnitude from the throttle (used by the external force "thrust"). -->
  <system file="propulsion"/>

  <!-- LADRC / LADRC-PPC inside JSBSim and its performance indexes (eqs. 52-54); idle until
       ladrc/engage = 1. Before the elevator path, so that the command acts in the same frame. -->
  <system file="ladrc_ppc"/>
  <system file="ladrc_metrics"/>

  <!-- Pitch-plane elevator path: trimmer path + Python command -> fin servo -> elevator. -->
  <system file="elevator"/>

  <external_reactions>
    <!-- [ours] 80 kN maximum thrust (ramjet class); 0.2248089 lbf/N -->
    <property value="80000.0"> asv/propulsion/max-thrust-N </property>
    <!-- Ablation switches (0 = off = full physics) -->
    <property value="0"> asv/ablation/cancel-gravity </property>
    <property value="0"> asv/ablation/cancel-lift </property>
    <property value="0"> asv/ablation/ideal-speed </property>
    <!-- [paper] Delta_2 of eq. (4): external pitch disturbance as an angular acceleration -->
    <property value="0"> asv/disturbance/qdot-deg_sec2 </property>

    <!-- ===== Perturbation hooks of the aerodynamics (1 = nominal) =====
         Declared here because JSBSim loads external_reactions before the systems and the
         aerodynamics after them: a scenario's timed events are a system writing these
         (declared later, the system would create them at 0 first). -->
    <property value="1.0"> asv/scale/m0 </property>
    <property value="1.0"> asv/scale/m-alpha </property>
    <property value="1.0"> asv/scale/m-alpha2 </property>
    <property value="1.0"> asv/scale/m-delta </property>
    <property value="1.0"> asv/scale/lift </property>
    <property value="1.0"> asv/scale/drag </property>
    <!-- air density scale: JSBSim's rho is read-only, so every aerodynamic force and moment
         uses asv/qbar-psf = qbar * scale; same V and Mach, density scaled ("rho +5 %") -->
    <property value="1.0"> asv/scale/rho </property>
    <!-- pitch-inertia scale: the aerodynamic pitching moment is divided by it.  Exact for the
         pitch channel (thrust passes through the CG); the gyroscopic coupling terms of the
         6-DOF equations still see the unscaled Iyy. -->
    <property value="1.0"> asv/scale/jz </property>
    <!-- 1 = pitch damping on, 0 = eq. (2) only -->
    <property value="1.0"> asv/ablation/pitch-damping </property>

    <!-- [ours] Thrust along body x through the CG (no pitching moment). The magnitude
         asv/propulsion/thrust-lbs = throttle * max thrust is computed in Systems/propulsion.xml. -->
    <force name="thrust" frame="BODY">
      <function>
        <property> asv/propulsion/thrust-lbs </property>
      </function>
      <location unit="M"> <x> 4.0 </x> <y> 0 </y> <z> 0 </z> </location>
      <direction> <x> 1 </x> <y> 0 </y> <z> 0 </z> </direction>
    </force>

    <!-- [paper] Delta_2 hook: a pure pitching moment Iyy * qdot_d (lbf ft), NOT divided by
         asv/scale/jz, so that it adds exactly qdot_d to the pitch acceleration (with p = r = 0
         the gyroscopic terms vanish and qdot = M / Iyy). -->
    <moment name="pitch-disturbance" frame="BODY">
      <function>
        <product>
          <property> inertia/iyy-slugs_ft2 </property>
          <property> asv/disturbance/qdot-deg_sec2 </property>
          <value> 0.017453292519943295 </value>
        </product>
      </function>
      <direction> <x> 0 </x> <y> 1 </y> <z> 0 </z> </direction>
    </moment>

    <!-- Ablation: cancel gravitation (mass * |g|, pointing up in the local NED frame).
         The rotating-Earth centrifugal/Coriolis terms are NOT cancelled (use flat_earth). -->
    <force name="cancel-gravity" frame="LOCAL">
      <function>
        <product>
          <property> asv/ablation/cancel-gravity </property>
          <property> inertia/mass-slugs </property>
          <property> accelerations/gravity-ft_sec2 </property>
        </product>
      </function>
      <location unit="M"> <x> 4.0 </x> <y> 0 </y> <z> 0 </z> </location>
      <direction> <x> 0 </x> <y> 0 </y> <z> -1 </z> </direction>
    </force>

    <!-- Ablation: cancel every non-gravity force normal to the velocity in the pitch plane,
         i.e. aerodynamic lift L and the thrust component T sin(alpha).  With gravity also
         cancelled the flight path stays straight and alpha changes only with theta
         (paper sect. 4.2: "the variation of alpha is the same as that of the pitch angle").
         Frame note (checked with 1.3.3): the WIND frame of external forces is the standard
         wind frame, FGForce::Transform() = FGAuxiliary::GetTw2b(): x along the air-relative
         velocity, z down in the plane of symmetry (the FGExternalForce.h text describing an
         x-aft/z-up frame does not match the code).  Lift acts along -z, so the cancelling
         force points along +z. -->
    <force name="cancel-lift" frame="WIND">
      <function>
        <product>
          <property> asv/ablation/cancel-lift </property>
          <sum>
            <property> asv/aero/force/lift-lbs </property>
            <product>
              <property> asv/propulsion/thrust-lbs </property>
              <sin> <property> aero/alpha-rad </property> </sin>
            </product>
          </sum>
        </product>
      </function>
      <location unit="M"> <x> 4.0 </x> <y> 0 </y> <z> 0 </z> </location>
      <direction> <x> 0 </x> <y> 0 </y> <z> 1 </z> </direction>
    </force>

    <!-- Ablation: constant airspeed.  Cancels the along-velocity component of drag and
         thrust, D - T cos(alpha) cos(beta), so only gravity acts along the path (none at
         gamma = 0 or with cancel-gravity).  WIND +x = along the velocity. -->
    <force name="ideal-speed" frame="WIND">
      <function>
        <product>
          <property> asv/ablation/ideal-speed </property>
          <difference>
            <property> asv/aero/force/drag-lbs </property>
            <product>
              <property> asv/propulsion/thrust-lbs </property>
              <cos> <property> aero/alpha-rad </property> </cos>
              <cos> <property> aero/beta-rad </property> </cos>
            </product>
          </difference>
        </product>
      </function>
      <location unit="M"> <x> 4.0 </x> <y> 0 </y> <z> 0 </z> </location>
      <direction> <x> 1 </x> <y> 0 </y> <z> 0 </z> </direction>
    </force>
  </external_reactions>

  <aerodynamics>
    <!-- ===== Pitch: eq. (2) of the paper, alpha and delta_z in degrees ===== -->
    <!-- [paper] sect. 4.2 coefficients -->
    <property value="0.0005">  asv/aero/m0 </property>
    <property value="-0.018">  asv/aero/m-alpha-per-deg </property>
    <property value="-0.003">  asv/aero/m-alpha2-per-deg2 </property>
    <property value="-0.035">  asv/aero/m-delta-per-deg </property>
    <!-- [ours] pitch damping Cmq per rad, L-referenced, times q L / (2V); typical slender
         missile value (Cmq ~ -20 ... -200 with L as reference length) -->
    <property value="-20.0">   asv/aero/cmq-per-rad </property>

    <!-- ===== Forces and lateral-directional terms, all [ours] ===== -->
    <!-- CL_alpha per deg, S = body cross-section: wing area several times S, Mach 3.4 linear
         theory 4/sqrt(M^2-1) = 1.23 /rad of wing area -> 0.35 /deg of body cross-section -->
    <property value="0.35">    asv/aero/cl-alpha-per-deg </property>
    <!-- lift of the control fins per deg of deflection (tail control, small) -->
    <property value="0.02">    asv/aero/cl-delta-per-deg </property>
    <!-- zero-lift drag of a supersonic missile referenced to body cross-section -->
    <property value="0.45">    asv/aero/cd0 </property>
    <!-- induced/wave drag due to lift, per deg^2 -->
    <property value="0.006">   asv/aero/cd-alpha2-per-deg2 </property>
    <!-- side force per deg of sideslip (body + fins) -->
    <property value="-0.10">   asv/aero/cy-beta-per-deg </property>
    <!-- weathercock stability per deg, L-referenced (positive = stable) -->
    <property value="0.015">   asv/aero/cn-beta-per-deg </property>
    <!-- roll due to sideslip per deg, d-referenced (small, wing-body) -->
    <property value="-0.0005"> asv/aero/cl-beta-per-deg </property>
    <!-- roll damping per rad, d-referenced, times p d / (2V) -->
    <property value="-0.5">    asv/aero/clp-per-rad </property>
    <!-- yaw damping per rad, L-referenced, times r L / (2V) (same as Cmq, axisymmetric) -->
    <property value="-20.0">   asv/aero/cnr-per-rad </property>

    <!-- ===== Top-level helper functions: evaluated first, NOT summed into any axis ===== -->
    <function name="asv/qbar-psf">
      <description> dynamic pressure with the density hook, psf </description>
      <product> <property> aero/qbar-psf </property> <property> asv/scale/rho </property> </product>
    </function>

    <function name="asv/aero/cm-paper">
      <description> [paper] eq. (2): m0 + m_a alpha + m_a2 alpha^2 + m_d delta (deg) </description>
      <sum>
        <product> <property> asv/aero/m0 </property> <property> asv/scale/m0 </property> </product>
        <product>
          <property> asv/aero/m-alpha-per-deg </property> <property> asv/scale/m-alpha </property>
          <property> aero/alpha-deg </property>
        </product>
        <product>
          <property> asv/aero/m-alpha2-per-deg2 </property> <property> asv/scale/m-alpha2 </property>
          <property> aero/alpha-deg </property> <property> aero/alpha-deg </property>
        </product>
        <product>
          <property> asv/aero/m-delta-per-deg </property> <property> asv/scale/m-delta </property>
          <property> fcs/elevator-pos-deg </property>
        </product>
      </sum>
    </function>

    <function name="asv/aero/cm-damping">
      <description> [ours] Cmq q L/(2V), wind-relative pitch rate </description>
      <product>
        <property> asv/ablation/pitch-damping </property>
        <property> asv/aero/cmq-per-rad </property>
        <property> aero/ci2vel </property>
        <property> velocities/q-aero-rad_sec </property>
      </product>
    </function>

    <function name="asv/aero/cm">
      <sum> <property> asv/aero/cm-paper </property> <property> asv/aero/cm-damping </property> </sum>
    </function>

    <function name="asv/aero/cl">
      <product>
        <property> asv/scale/lift </property>
        <sum>
          <product> <property> asv/aero/cl-alpha-per-deg </property> <property> aero/alpha-deg </property> </product>
          <product> <property> asv/aero/cl-delta-per-deg </property> <property> fcs/elevator-pos-deg </property> </product>
        </sum>
      </product>
    </function>

    <function name="asv/aero/cd">
      <product>
        <property> asv/scale/drag </property>
        <sum>
          <property> asv/aero/cd0 </property>
          <product>
            <property> asv/aero/cd-alpha2-per-deg2 </property>
            <property> aero/alpha-deg </property> <property> aero/alpha-deg </property>
          </product>
        </sum>
      </product>
    </function>

    <!-- ===== Axes: dimensional forces (lbf) and moments (lbf ft) only ===== -->
    <axis name="DRAG">
      <function name="asv/aero/force/drag-lbs">
        <product>
          <property> asv/qbar-psf </property> <property> metrics/Sw-sqft </property>
          <property> asv/aero/cd </property>
        </product>
      </function>
    </axis>

    <axis name="SIDE">
      <function name="asv/aero/force/side-lbs">
        <product>
          <property> asv/qbar-psf </property> <property> metrics/Sw-sqft </property>
          <property> asv/aero/cy-beta-per-deg </property> <property> aero/beta-deg </property>
        </product>
      </function>
    </axis>

    <axis name="LIFT">
      <function name="asv/aero/force/lift-lbs">
        <product>
          <property> asv/qbar-psf </property> <property> metrics/Sw-sqft </property>
          <property> asv/aero/cl </property>
        </product>
      </function>
    </axis>

    <axis name="ROLL">
      <function name="asv/aero/moment/roll-lbsft">
        <product>
          <property> asv/qbar-psf </property> <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <sum>
            <product> <property> asv/aero/cl-beta-per-deg </property> <property> aero/beta-deg </property> </product>
            <product>
              <property> asv/aero/clp-per-rad </property> <property> aero/bi2vel </property>
              <property> velocities/p-aero-rad_sec </property>
            </product>
          </sum>
        </product>
      </function>
    </axis>

    <axis name="PITCH">
      <!-- M = qbar S L Cm / (jz scale); positive nose-up -->
      <function name="asv/aero/moment/pitch-lbsft">
        <quotient>
          <product>
            <property> asv/qbar-psf </property> <property> metrics/Sw-sqft </property>
            <property> metrics/cbarw-ft </property> <property> asv/aero/cm </property>
          </product>
          <property> asv/scale/jz </property>
        </quotient>
      </function>
    </axis>

    <axis name="YAW">
      <function name="asv/aero/moment/yaw-lbsft">
        <product>
          <property> asv/qbar-psf </property> <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <sum>
            <product> <property> asv/aero/cn-beta-per-deg </property> <property> aero/beta-deg </property> </product>
            <product>
              <property> asv/aero/cnr-per-rad </property> <property> aero/ci2vel </property>
              <property> velocities/r-aero-rad_sec </property>
            </product>
          </sum>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
