<?xml version="1.0"?>
<!--
  acas-fdm autopilot: the inner loops, run by JSBSim itself inside every model step.

  This file is a template (Python string.Template): acas_fdm/dynamics/jsbsim_model.py fills
  every $${...} from the type's aircraft_configs/<type>.toml ([autopilot] gains, [envelope]
  limits converted to JSBSim units) and writes the result into a generated systems folder.

  Setpoints, written by Python once per cycle (project namespace acas/):
    acas/bank-cmd-rad     commanded bank angle, right wing down positive
    acas/vs-cmd-fps       commanded vertical speed (rate of altitude)
    acas/tas-cmd-kts      commanded true airspeed
  Engagement and start values, written by Python:
    acas/ap-engage        0 (during trim): the throttles keep the trim's value;
                          1: the autothrottle flies them
    acas/ap-integrator-trigger  -1 (during trim): every integrator below is held at zero;
                          0: they integrate
    acas/vs-trim-fps      vertical speed at engagement (start of the vertical-speed reference)
    acas/throttle-trim-norm  trimmed throttle (the autothrottle adds to it)

  Bank reference: the command through a rate limiter at the type's roll rate.
  Vertical-speed reference: a rate-limited first-order prefilter, an integrator fed by
  clip(k (command - reference), +-a), a = 0.8 of the type's vertical-acceleration
  limit, so the climb or descent starts and stops within it. Python keeps the command
  within the type's vertical-speed limits.

  Loops (signs: positive aileron rolls right, positive elevator pitches nose down):
    aileron  = ff_phi phi_ref + kp_phi (phi_ref - phi) - kd_p p   -> fcs/roll-trim-cmd-norm
    elevator = -ff_n dn - kp_vs e - ki_vs int(e) + kd_q q,  e = vs_ref - hdot
               dn = 1 / cos(phi) - 1 + (d vs_ref / dt) / g   (load-factor feed-forward)
                                                               -> fcs/elevator-cmd-norm
    throttle = throttle_trim + kp_v e_v + ki_v int(e_v),  e_v = clip(v_cmd - v, +-dv)
                                                               -> fcs/throttle-cmd-norm[i]
  The autothrottle's integral is held while the throttle is at a stop (0 or 1) and its
  error pushes it further (conditional integration, acas/ap/at-hold): it leaves idle as
  soon as the speed falls through its command. Without it (issue 9) the integral wound up
  at idle through a descent's overspeed and kept the throttle closed 30-40 s after the
  speed had fallen below the command: the airliner decelerated 50 kt below it, its
  vertical-speed PI lagged the ever larger lift it needed (-415 ft/min under a 0 ft/min
  command) and it sank beyond the logic's vertical band, or below its minimum speed.
  The trim moves fcs/aileron-cmd-norm, fcs/pitch-trim-cmd-norm and the throttles, so the
  roll and pitch outputs (summed with those by every model's FCS) need no switch: the trim
  simply trims the aircraft with its autopilot. The models' own yaw dampers coordinate the
  turns (sideslip stays below 1.5 deg).
  The component count is kept small on purpose (each costs about 50 ns per run), and the
  channels run at a fraction of the model rate (execrate: attitude loops 60 Hz, autothrottle
  30 Hz; EXECRATE_* in jsbsim_model.py). Integrators and rate limits use the channel's step.
-->
<system name="acas-autopilot">

  <property value="0">acas/ap-engage</property>
  <property value="-1">acas/ap-integrator-trigger</property>
  <property value="0">acas/bank-cmd-rad</property>
  <property value="0">acas/vs-cmd-fps</property>
  <property value="0">acas/tas-cmd-kts</property>
  <property value="0">acas/vs-trim-fps</property>
  <property value="0">acas/throttle-trim-norm</property>
  <!-- The autothrottle's anti-windup trigger (-1 during trim, 1: hold, 0: integrate),
       written at the end of its channel, read by its integrator at the next step -->
  <property value="-1">acas/ap/at-hold</property>

  <channel name="acas-references" execrate="${execrate_attitude}">
    <actuator name="acas/ap/bank-ref-rad">
      <input>acas/bank-cmd-rad</input>
      <rate_limit>${roll_rate_rad_s}</rate_limit>
      <clipto><min>-${bank_limit_rad}</min><max>${bank_limit_rad}</max></clipto>
    </actuator>
    <fcs_function name="acas/ap/vs-ref-rate-fps2">
      <function>
        <product>
          <value>${prefilter_gain_per_s}</value>
          <difference>
            <difference>
              <property>acas/vs-cmd-fps</property>
              <property>acas/vs-trim-fps</property>
            </difference>
            <property>acas/ap/vs-ref-int-fps</property>
          </difference>
        </product>
      </function>
      <clipto><min>-${vert_accel_max_fps2}</min><max>${vert_accel_max_fps2}</max></clipto>
    </fcs_function>
    <pid name="acas/ap/vs-ref-int-fps">
      <input>acas/ap/vs-ref-rate-fps2</input>
      <kp>0.0</kp>
      <ki>1.0</ki>
      <kd>0.0</kd>
      <trigger>acas/ap-integrator-trigger</trigger>
    </pid>
  </channel>

  <channel name="acas-roll" execrate="${execrate_attitude}">
    <fcs_function name="acas/ap/aileron-cmd-norm">
      <function>
        <sum>
          <product>
            <value>${roll_ff_plus_kp_norm_per_rad}</value>
            <property>acas/ap/bank-ref-rad</property>
          </product>
          <product>
            <value>-${roll_kp_norm_per_rad}</value>
            <property>attitude/phi-rad</property>
          </product>
          <product>
            <value>-${roll_kd_norm_per_rad_per_s}</value>
            <property>velocities/p-rad_sec</property>
          </product>
        </sum>
      </function>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
      <output>fcs/roll-trim-cmd-norm</output>
    </fcs_function>
  </channel>

  <channel name="acas-pitch" execrate="${execrate_attitude}">
    <!-- e = vs_ref - hdot, vs_ref = vs_trim + its prefilter integral -->
    <summer name="acas/ap/vs-err-fps">
      <input>acas/vs-trim-fps</input>
      <input>acas/ap/vs-ref-int-fps</input>
      <input>-velocities/h-dot-fps</input>
    </summer>
    <pid name="acas/ap/pitch-pi-norm">
      <input>acas/ap/vs-err-fps</input>
      <kp>${vs_kp_norm_per_fps}</kp>
      <ki>${vs_ki_norm_per_ft}</ki>
      <kd>0.0</kd>
      <trigger>acas/ap-integrator-trigger</trigger>
    </pid>
    <fcs_function name="acas/ap/elevator-cmd-norm">
      <function>
        <sum>
          <product>
            <value>-${pitch_ff_norm_per_g}</value>
            <sum>
              <quotient>
                <value>1.0</value>
                <cos><property>attitude/phi-rad</property></cos>
              </quotient>
              <value>-1.0</value>
              <quotient>
                <property>acas/ap/vs-ref-rate-fps2</property>
                <value>32.174</value>
              </quotient>
            </sum>
          </product>
          <product>
            <value>-1.0</value>
            <property>acas/ap/pitch-pi-norm</property>
          </product>
          <product>
            <value>${pitch_kd_norm_per_rad_per_s}</value>
            <property>velocities/q-rad_sec</property>
          </product>
        </sum>
      </function>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
      <output>fcs/elevator-cmd-norm</output>
    </fcs_function>
  </channel>

  <channel name="acas-autothrottle" execrate="${execrate_speed}">
    <summer name="acas/ap/tas-err-kts">
      <input>acas/tas-cmd-kts</input>
      <input>-velocities/vtrue-kts</input>
      <clipto><min>-${tas_err_max_kts}</min><max>${tas_err_max_kts}</max></clipto>
    </summer>
    <pid name="acas/ap/at-pi-norm">
      <input>acas/ap/tas-err-kts</input>
      <kp>${speed_kp_norm_per_kt}</kp>
      <ki>${speed_ki_norm_per_kt_s}</ki>
      <kd>0.0</kd>
      <trigger>acas/ap/at-hold</trigger>
    </pid>
    <summer name="acas/ap/throttle-cmd-norm">
      <input>acas/throttle-trim-norm</input>
      <input>acas/ap/at-pi-norm</input>
      <clipto><min>0.0</min><max>1.0</max></clipto>
    </summer>
    <switch name="acas/ap/throttle-out-norm">
      <default value="fcs/throttle-cmd-norm[0]"/>
      <test value="acas/ap/throttle-cmd-norm">
        acas/ap-engage GT 0.5
      </test>
${throttle_outputs}
    </switch>
    <!-- Hold the autothrottle's integral while the throttle is at a stop and the error
         pushes it further (conditional integration): no wind-up at idle or full thrust -->
    <fcs_function name="acas/ap/at-hold-calc">
      <function>
        <ifthen>
          <lt><property>acas/ap-integrator-trigger</property><value>-0.5</value></lt>
          <value>-1.0</value>
          <ifthen>
            <or>
              <and>
                <ge>
                  <sum>
                    <property>acas/throttle-trim-norm</property>
                    <property>acas/ap/at-pi-norm</property>
                  </sum>
                  <value>1.0</value>
                </ge>
                <gt><property>acas/ap/tas-err-kts</property><value>0.0</value></gt>
              </and>
              <and>
                <le>
                  <sum>
                    <property>acas/throttle-trim-norm</property>
                    <property>acas/ap/at-pi-norm</property>
                  </sum>
                  <value>0.0</value>
                </le>
                <lt><property>acas/ap/tas-err-kts</property><value>0.0</value></lt>
              </and>
            </or>
            <value>1.0</value>
            <value>0.0</value>
          </ifthen>
        </ifthen>
      </function>
      <output>acas/ap/at-hold</output>
    </fcs_function>
  </channel>

</system>
