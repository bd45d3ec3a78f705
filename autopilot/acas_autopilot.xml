<?xml version="1.0"?>
<!--
  acas-fdm autopilot: the inner loops, run by JSBSim itself at the model rate (120 Hz).

  This file is a template (Python string.Template): acas_fdm/dynamics/jsbsim_model.py fills
  every $${...} from the type's aircraft_configs/<type>.toml ([autopilot] gains, [envelope]
  limits converted to JSBSim units) and writes the result into a generated systems folder.

  Setpoints, written by Python once per cycle (project namespace acas/):
    acas/bank-cmd-rad     commanded bank angle, right wing down positive
    acas/vs-cmd-fps       commanded vertical speed (rate of geodetic altitude)
    acas/tas-cmd-kts      commanded true airspeed
  Engagement and start values, written by Python after trim:
    acas/ap-engage        0: loops pass the model's own commands through, integrators reset
                          1: loops drive fcs/aileron-cmd-norm, fcs/elevator-cmd-norm and
                             every fcs/throttle-cmd-norm[i]
    acas/vs-trim-fps      vertical speed at engagement (start of the vertical-speed reference)
    acas/tas-trim-kts     true airspeed at engagement (start of the speed reference)
    acas/throttle-trim-norm  trimmed throttle (the autothrottle adds to it)

  Each reference goes through a rate-limited first-order prefilter, an integrator fed by
  clip(k * (command - reference), -rate, +rate): the bank reference moves at most at the
  type's roll rate, the vertical-speed reference at most at its vertical-acceleration limit,
  the speed reference at most at its longitudinal-acceleration limit.

  Loops (signs: positive aileron rolls right, positive elevator pitches nose down):
    aileron  = ff_phi phi_ref + kp_phi (phi_ref - phi) + ki_phi int(phi_ref - phi) - kd_p p
    elevator = -ff_n dn - (kp_vs (vs_ref - hdot) + ki_vs int(vs_ref - hdot)) + kd_q q
               dn = 1 / cos(phi) - 1 + (d vs_ref / dt) / g   (load-factor feed-forward)
    throttle = throttle_trim + kp_v (v_ref - v) + ki_v int(v_ref - v)
  The models' own yaw dampers coordinate the turns (sideslip stays below 1 deg).
-->
<system name="acas-autopilot">

  <property value="0">acas/ap-engage</property>
  <property value="0">acas/bank-cmd-rad</property>
  <property value="0">acas/vs-cmd-fps</property>
  <property value="0">acas/tas-cmd-kts</property>
  <property value="0">acas/vs-trim-fps</property>
  <property value="0">acas/tas-trim-kts</property>
  <property value="0">acas/throttle-trim-norm</property>
  <!-- the prefilter outputs, read one frame later by their own error summers -->
  <property value="0">acas/ap/bank-ref-rad</property>
  <property value="0">acas/ap/vs-ref-fps</property>
  <property value="0">acas/ap/tas-ref-kts</property>

  <channel name="acas-engage">
    <!-- -1 while disengaged: every integrator below is held at zero. -->
    <summer name="acas/ap/integrator-trigger">
      <input>acas/ap-engage</input>
      <bias>-1.0</bias>
    </summer>
  </channel>

  <channel name="acas-references">
    <!-- bank reference [rad] -->
    <summer name="acas/ap/bank-ref-err-rad">
      <input>acas/bank-cmd-rad</input>
      <input>-acas/ap/bank-ref-rad</input>
      <clipto><min>-${bank_limit_x2_rad}</min><max>${bank_limit_x2_rad}</max></clipto>
    </summer>
    <pure_gain name="acas/ap/bank-ref-rate-rad_sec">
      <input>acas/ap/bank-ref-err-rad</input>
      <gain>${prefilter_gain_per_s}</gain>
      <clipto><min>-${roll_rate_rad_s}</min><max>${roll_rate_rad_s}</max></clipto>
    </pure_gain>
    <pid name="acas/ap/bank-ref-int-rad">
      <input>acas/ap/bank-ref-rate-rad_sec</input>
      <kp>0.0</kp>
      <ki>1.0</ki>
      <kd>0.0</kd>
      <trigger>acas/ap/integrator-trigger</trigger>
    </pid>
    <pure_gain name="acas/ap/bank-ref-clip-rad">
      <input>acas/ap/bank-ref-int-rad</input>
      <gain>1.0</gain>
      <clipto><min>-${bank_limit_rad}</min><max>${bank_limit_rad}</max></clipto>
      <output>acas/ap/bank-ref-rad</output>
    </pure_gain>

    <!-- vertical-speed reference [ft/s] -->
    <summer name="acas/ap/vs-ref-err-fps">
      <input>acas/vs-cmd-fps</input>
      <input>-acas/ap/vs-ref-fps</input>
    </summer>
    <pure_gain name="acas/ap/vs-ref-rate-fps2">
      <input>acas/ap/vs-ref-err-fps</input>
      <gain>${prefilter_gain_per_s}</gain>
      <clipto><min>-${vert_accel_max_fps2}</min><max>${vert_accel_max_fps2}</max></clipto>
    </pure_gain>
    <pid name="acas/ap/vs-ref-int-fps">
      <input>acas/ap/vs-ref-rate-fps2</input>
      <kp>0.0</kp>
      <ki>1.0</ki>
      <kd>0.0</kd>
      <trigger>acas/ap/integrator-trigger</trigger>
    </pid>
    <summer name="acas/ap/vs-ref-sum-fps">
      <input>acas/vs-trim-fps</input>
      <input>acas/ap/vs-ref-int-fps</input>
      <clipto><min>${vs_min_fps}</min><max>${vs_max_fps}</max></clipto>
      <output>acas/ap/vs-ref-fps</output>
    </summer>

    <!-- true-airspeed reference [kt] -->
    <summer name="acas/ap/tas-ref-err-kts">
      <input>acas/tas-cmd-kts</input>
      <input>-acas/ap/tas-ref-kts</input>
    </summer>
    <pure_gain name="acas/ap/tas-ref-rate-kts_sec">
      <input>acas/ap/tas-ref-err-kts</input>
      <gain>${prefilter_gain_per_s}</gain>
      <clipto><min>-${long_accel_max_kts_sec}</min><max>${long_accel_max_kts_sec}</max></clipto>
    </pure_gain>
    <pid name="acas/ap/tas-ref-int-kts">
      <input>acas/ap/tas-ref-rate-kts_sec</input>
      <kp>0.0</kp>
      <ki>1.0</ki>
      <kd>0.0</kd>
      <trigger>acas/ap/integrator-trigger</trigger>
    </pid>
    <summer name="acas/ap/tas-ref-sum-kts">
      <input>acas/tas-trim-kts</input>
      <input>acas/ap/tas-ref-int-kts</input>
      <output>acas/ap/tas-ref-kts</output>
    </summer>
  </channel>

  <channel name="acas-roll">
    <summer name="acas/ap/bank-err-rad">
      <input>acas/ap/bank-ref-rad</input>
      <input>-attitude/phi-rad</input>
    </summer>
    <pure_gain name="acas/ap/roll-p-norm">
      <input>acas/ap/bank-err-rad</input>
      <gain>${roll_kp_norm_per_rad}</gain>
    </pure_gain>
    <pid name="acas/ap/roll-i-norm">
      <input>acas/ap/bank-err-rad</input>
      <kp>0.0</kp>
      <ki>${roll_ki_norm_per_rad_s}</ki>
      <kd>0.0</kd>
      <trigger>acas/ap/integrator-trigger</trigger>
      <clipto><min>-0.5</min><max>0.5</max></clipto>
    </pid>
    <pure_gain name="acas/ap/roll-d-norm">
      <input>velocities/p-rad_sec</input>
      <gain>${roll_kd_norm_per_rad_per_s}</gain>
    </pure_gain>
    <!-- the aileron a steady turn needs, proportional to the bank reference -->
    <pure_gain name="acas/ap/roll-ff-norm">
      <input>acas/ap/bank-ref-rad</input>
      <gain>${roll_ff_norm_per_rad}</gain>
    </pure_gain>
    <summer name="acas/ap/aileron-cmd-norm">
      <input>acas/ap/roll-ff-norm</input>
      <input>acas/ap/roll-p-norm</input>
      <input>acas/ap/roll-i-norm</input>
      <input>-acas/ap/roll-d-norm</input>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
    </summer>
    <switch name="acas/ap/aileron-out-norm">
      <default value="fcs/aileron-cmd-norm"/>
      <test value="acas/ap/aileron-cmd-norm">
        acas/ap-engage GT 0.5
      </test>
      <output>fcs/aileron-cmd-norm</output>
    </switch>
  </channel>

  <channel name="acas-pitch">
    <summer name="acas/ap/vs-err-fps">
      <input>acas/ap/vs-ref-fps</input>
      <input>-velocities/h-dot-fps</input>
    </summer>
    <pure_gain name="acas/ap/pitch-p-norm">
      <input>acas/ap/vs-err-fps</input>
      <gain>${vs_kp_norm_per_fps}</gain>
    </pure_gain>
    <pid name="acas/ap/pitch-i-norm">
      <input>acas/ap/vs-err-fps</input>
      <kp>0.0</kp>
      <ki>${vs_ki_norm_per_ft}</ki>
      <kd>0.0</kd>
      <trigger>acas/ap/integrator-trigger</trigger>
      <clipto><min>-0.8</min><max>0.8</max></clipto>
    </pid>
    <pure_gain name="acas/ap/pitch-d-norm">
      <input>velocities/q-rad_sec</input>
      <gain>${pitch_kd_norm_per_rad_per_s}</gain>
    </pure_gain>
    <!-- load-factor increment the references ask for: turn (1/cos(phi) - 1) plus the
         vertical acceleration of the vertical-speed reference; elevator feed-forward -->
    <pure_gain name="acas/ap/phi-clip-rad">
      <input>attitude/phi-rad</input>
      <gain>1.0</gain>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
    </pure_gain>
    <fcs_function name="acas/ap/dn-ff-g">
      <function>
        <sum>
          <quotient>
            <value>1.0</value>
            <cos><property>acas/ap/phi-clip-rad</property></cos>
          </quotient>
          <value>-1.0</value>
          <quotient>
            <property>acas/ap/vs-ref-rate-fps2</property>
            <value>32.174</value>
          </quotient>
        </sum>
      </function>
    </fcs_function>
    <pure_gain name="acas/ap/pitch-ff-norm">
      <input>acas/ap/dn-ff-g</input>
      <gain>${pitch_ff_norm_per_g}</gain>
    </pure_gain>
    <summer name="acas/ap/elevator-cmd-norm">
      <input>-acas/ap/pitch-ff-norm</input>
      <input>-acas/ap/pitch-p-norm</input>
      <input>-acas/ap/pitch-i-norm</input>
      <input>acas/ap/pitch-d-norm</input>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
    </summer>
    <switch name="acas/ap/elevator-out-norm">
      <default value="fcs/elevator-cmd-norm"/>
      <test value="acas/ap/elevator-cmd-norm">
        acas/ap-engage GT 0.5
      </test>
      <output>fcs/elevator-cmd-norm</output>
    </switch>
  </channel>

  <channel name="acas-autothrottle">
    <summer name="acas/ap/tas-err-kts">
      <input>acas/ap/tas-ref-kts</input>
      <input>-velocities/vtrue-kts</input>
    </summer>
    <pure_gain name="acas/ap/at-p-norm">
      <input>acas/ap/tas-err-kts</input>
      <gain>${speed_kp_norm_per_kt}</gain>
    </pure_gain>
    <pid name="acas/ap/at-i-norm">
      <input>acas/ap/tas-err-kts</input>
      <kp>0.0</kp>
      <ki>${speed_ki_norm_per_kt_s}</ki>
      <kd>0.0</kd>
      <trigger>acas/ap/integrator-trigger</trigger>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
    </pid>
    <summer name="acas/ap/throttle-cmd-norm">
      <input>acas/throttle-trim-norm</input>
      <input>acas/ap/at-p-norm</input>
      <input>acas/ap/at-i-norm</input>
      <clipto><min>0.0</min><max>1.0</max></clipto>
    </summer>
    <switch name="acas/ap/throttle-out-norm">
      <default value="fcs/throttle-cmd-norm[0]"/>
      <test value="acas/ap/throttle-cmd-norm">
        acas/ap-engage GT 0.5
      </test>
${throttle_outputs}
    </switch>
  </channel>

</system>
