# wpg node suite (src/wpg_ros), ROS 2 parameter-file form: one section per node.
# Pattern parameters (T, z_c, N_L, timing, IK) come from params/pattern.yaml (pattern_params: ""
# = that file). nao_hal's parameters are in params/nao_hal.yaml.
# Start one node alone: wpg node preview_controller [--params FILE] [--ros-args ...]
# use_sim_time: false on purpose. The pipeline runs on the ticks of /joint_states and stamps
# every message with its sample time (k T) whatever its clock; the node clock only stamps
# /diagnostics. With use_sim_time every node also takes a /clock callback per tick (~0.8 ms of
# CPU each, bench/ros.py: 53 -> 61 lock-step ticks/s without). Set it true (-p use_sim_time:=true)
# if you want /diagnostics in simulated time.
# Every node also has sched_priority (default 0 = the normal scheduler; N in 1..99: its process
# runs under SCHED_FIFO at N, for a real robot or a loaded machine; needs CAP_SYS_NICE or an
# rtprio limit, else a WARN and normal scheduling).
# wpg_demo: not a node; what `wpg demo --realtime` (and bench/ros.py) add as -p overrides.
wpg_demo:
  ros__parameters:
    realtime:
      nao_hal: {sched_priority: 30}
      # the tick's chain highest; start_delay_ticks: stage 1's pre-roll (N_L + 2 samples)
      # runs before the first command is due, not in the ticks after it; command_lead 1: the
      # command of tick k + 1 is made at tick k (nao_hal keeps it for its tick), so the chain
      # has a period of slack; extra_lead 3: the stage-1 chain (lower priority) has 2 ticks
      preview_controller: {sched_priority: 25, start_delay_ticks: 50, command_lead: 1,
                           extra_lead: 3}
      pik_stage2: {sched_priority: 25}
      pik_stage1: {sched_priority: 20}
      head_tracker: {sched_priority: 20}
      zmp_estimator: {sched_priority: 20}
      footstep_planner: {sched_priority: 0}   # its A* worker thread stays under the normal scheduler
      # closed loop: the last link of the tick's chain, command_lead 0 (command k from the state
      # of tick k: with 1, a period of slack but a period more of feedback latency, and the
      # measured ZMP error is the open loop's again: 23.8 mm rms vs 15.7); sensor_wait 5 ms: a
      # late reading is not waited for into the next period
      stabilizer: {sched_priority: 25, sensor_wait: 0.005}
footstep_planner:
  ros__parameters:
    use_sim_time: false
    pattern_params: ""
    model_params: ""
    margin_samples: 20       # a plan starts this many samples after the stage-1 frontier
    planning_lead_samples: 40  # a goal's search (worker thread) cuts the plan this much later
    cmd_vel_steps: 4         # /cmd_vel: steps of the twist per plan (then the closing steps);
                             # > (N_L T + margin) / (T_ss + T_ds) so a replan always comes in time
    max_forward: 0.05        # step limits of the planner and /cmd_vel (wpg_core.planner.PlannerLimits)
    max_backward: 0.03
    max_lateral: 0.01        # the feet open to 0.12 m at most: params/planner.yaml step_y
    max_turn: 0.15
    separation: 0.1
preview_controller:
  ros__parameters:
    use_sim_time: false
    pattern_params: ""
    wait_for_graph: true     # start the pipeline only when every node of the suite is matched
    settle_time: 0.3         # s (wall) after the graph is complete, before the first sample
    start_delay_ticks: 0     # sample 0 = this many ticks after the graph is complete (real time:
                             # see wpg_demo.realtime; lock-step needs none)
    command_lead: 0          # at tick k, stage 2 (the joint command) runs to sample k + this
                             # (<= extra_lead - 1; real time: see wpg_demo.realtime)
    extra_lead: 1            # stage 1 runs N_L + 1 + extra_lead samples ahead of stage 2
pik_stage1:
  ros__parameters:
    use_sim_time: false
    pattern_params: ""
    model_params: ""
    stage: 1                 # 1: /wpg/stage1/tasks -> /wpg/stage1/*; 2: /wpg/stage2/tasks -> /joint_commands
    solver: ""               # "" = pattern.yaml ik.solver (qp | nullspace)
    ik_try_max: -1           # -1 = pattern.yaml ik.try_max (tests inject a non-converging IK with 0)
    accept_position: 1.0e-3  # a non-converged IK result is still used if every task error is
    accept_orientation: 0.0087  # below these (m, rad, rad: the accuracy targets 1 mm, 0.5 deg,
    accept_gaze: 0.0175      # 1 deg); otherwise: fault, hold the last safe posture
pik_stage2:
  ros__parameters:
    use_sim_time: false
    pattern_params: ""
    model_params: ""
    stage: 2
    solver: ""
    ik_try_max: -1
    accept_position: 1.0e-3  # a non-converged IK result is still used if every task error is
    accept_orientation: 0.0087  # below these (m, rad, rad: the accuracy targets 1 mm, 0.5 deg,
    accept_gaze: 0.0175      # 1 deg); otherwise: fault, hold the last safe posture
    output_topic: /joint_commands  # wpg demo --closed-loop: /wpg/joint_commands/feedforward
                             # (the stabilizer node then publishes /joint_commands)
# stabilizer: closed loop only (wpg demo --closed-loop): pik_stage2's feed-forward corrected
# from the sensors (wpg_core.stabilizer, its parameters in params/stabilizer.yaml) onto
# /joint_commands, every tick.
stabilizer:
  ros__parameters:
    use_sim_time: false
    pattern_params: ""
    model_params: ""
    stabilizer_params: ""    # stabilizer YAML; "" = params/stabilizer.yaml (enabled: false: the
                             # feed-forward, bit for bit)
    sensor_timeout: 0.05     # s of sample time without a reading of /joint_states, /wpg/fsr or
                             # /imu: that sensor is missing -> ERROR, fall back to feed-forward
    sensor_wait: 0.05        # s (wall) a tick waits for a late reading once its first reading and
                             # its feed-forward came (lock-step: as long as it takes, up to this;
                             # real time: see wpg_demo.realtime)
    command_lead: 0          # the command of sample j from the state of tick j - this (lock-step:
                             # 0; real time: 1 gives a period of slack, a period more latency)
zmp_estimator:
  ros__parameters:
    use_sim_time: false
    pattern_params: ""
    model_params: ""
    joints_topic: /joint_commands  # the stage-2 motion /wpg/zmp/real is of (wpg demo --closed-loop:
                                   # /wpg/joint_commands/feedforward, the pattern's, not the corrected)
head_tracker:
  ros__parameters:
    use_sim_time: false
    pattern_params: ""
    model_params: ""
    angular_speed: 1.0       # rad/s: how fast the aim point turns to a new landmark, seen from the head
    head_height: 0.42        # m: approximate height of the head frame above the floor
    range_margin: 0.05       # rad kept inside the HeadYaw/HeadPitch limits
# foxglove_bridge: not in the walking chain; `wpg demo --foxglove` starts it (the Foxglove app
# connects to ws://host:port; docs/foxglove/wpg_layout.json is its layout).
foxglove_bridge:
  ros__parameters:
    use_sim_time: false
    pattern_params: ""
    model_params: ""
    host: "127.0.0.1"        # 0.0.0.0: reachable from other machines
    port: 8765               # the Foxglove app's default; 0: any free port
    max_rate_hz: 40.0        # each stream (and /tf) is sent at most this often (wall clock)
# descriptors: not a node. The description and range (inclusive) or choices of every parameter
# above; each node declares its parameters with these (wpg_ros.runtime.parameters), so a bad
# value is refused at start-up with a message naming it.
descriptors:
  ros__parameters:
    pattern_params: {description: "pattern parameter YAML (T, z_c, N_L, timing, IK); '' = params/pattern.yaml"}
    model_params: {description: "NAO model YAML; '' = params/nao.yaml"}
    sched_priority: {description: "0: normal scheduler; 1..99: SCHED_FIFO at this priority", range: [0, 99]}
    margin_samples: {description: "a plan starts this many samples after the stage-1 frontier", range: [0, 100000]}
    planning_lead_samples: {description: "a goal's search cuts the plan this many samples later", range: [0, 100000]}
    cmd_vel_steps: {description: "/cmd_vel: steps of the twist per plan, then the closing steps", range: [1, 1000]}
    max_forward: {description: "longest forward step (m), planner and /cmd_vel", range: [0.0, 0.2]}
    max_backward: {description: "longest backward step (m)", range: [0.0, 0.2]}
    max_lateral: {description: "widest side step beyond the stance width (m)", range: [0.0, 0.2]}
    max_turn: {description: "largest turn per step (rad)", range: [0.0, 1.0]}
    separation: {description: "stance width between the sole frames (m)", range: [0.05, 0.3]}
    wait_for_graph: {description: "start the pipeline only when every node of the suite is matched"}
    settle_time: {description: "wall time (s) after the graph is complete, before the first sample", range: [0.0, 60.0]}
    start_delay_ticks: {description: "sample 0 is this many ticks after the graph is complete", range: [0, 100000]}
    command_lead: {description: "at tick k the commands up to sample k + this are made (preview_controller: stage 2, <= extra_lead - 1; stabilizer: from the state of tick k)", range: [0, 100]}
    extra_lead: {description: "stage 1 runs N_L + 1 + this samples ahead of stage 2", range: [1, 100]}
    stage: {description: "1: /wpg/stage1/tasks -> /wpg/stage1/*; 2: /wpg/stage2/tasks -> /joint_commands", range: [1, 2]}
    solver: {description: "PIK solver; '' = pattern.yaml ik.solver", choices: ["", qp, nullspace]}
    ik_try_max: {description: "PIK iteration bound; -1 = pattern.yaml ik.try_max", range: [-1, 100000]}
    accept_position: {description: "a non-converged IK result is used if its position errors are below this (m)", range: [0.0, 1.0]}
    accept_orientation: {description: "... and its orientation errors below this (rad)", range: [0.0, 3.15]}
    accept_gaze: {description: "... and its gaze error below this (rad)", range: [0.0, 3.15]}
    output_topic: {description: "stage 2: where the joint commands go (closed loop: the stabilizer's input)", choices: [/joint_commands, /wpg/joint_commands/feedforward]}
    joints_topic: {description: "zmp_estimator: the stage-2 joint motion of /wpg/zmp/real", choices: [/joint_commands, /wpg/joint_commands/feedforward]}
    stabilizer_params: {description: "stabilizer parameter YAML; '' = params/stabilizer.yaml"}
    sensor_timeout: {description: "s of sample time without a sensor reading: missing, fall back to feed-forward", range: [0.001, 10.0]}
    sensor_wait: {description: "s (wall) a tick waits for a late sensor reading once its first came", range: [0.0, 1.0]}
    angular_speed: {description: "how fast the aim turns to a new landmark, seen from the head (rad/s)", range: [1.0e-6, 100.0]}
    head_height: {description: "approximate height of the head frame above the floor (m)", range: [0.0, 2.0]}
    range_margin: {description: "margin kept inside the HeadYaw/HeadPitch limits (rad)", range: [0.0, 1.0]}
    host: {description: "address the Foxglove WebSocket server binds to"}
    port: {description: "TCP port of the Foxglove WebSocket server (0: any free port)", range: [0, 65535]}
    max_rate_hz: {description: "each forwarded stream and /tf at most this often (Hz, wall clock)", range: [1.0, 1000.0]}
