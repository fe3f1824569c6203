# nao_hal: the NAO hardware-abstraction node (wpg_ros.nao_hal), ROS 2 parameter-file form.
# Use: python -m wpg_ros.nao_hal --ros-args --params-file params/nao_hal.yaml -p mode:=realtime
nao_hal:
  ros__parameters:
    period: 0.01             # T (s): one tick; simulated time advances by T per tick
    watchdog_periods: 3      # no command for this many periods -> hold the last safe posture, WARN
    backend: kinematic       # kinematic (perfect tracking) | mujoco (physics, params/physics.yaml)
                             # | lola (a NAO V6 or `wpg lola-sim` over LoLA's socket: its 12 ms
                             # clock drives the node, whatever `mode` says)
    lola_socket: /tmp/robocup  # backend lola: LoLA's unix socket (retried until LoLA is up)
    disturbance: ""          # backend mujoco: a disturbance file (params/disturbances/*.yaml), "" none
    mode: lockstep           # lockstep: tick k+1 waits for the command of tick k (or the watchdog)
                             # realtime: a wall-clock timer ticks every period
    publish_clock: true      # publish /clock (simulated time k*T, starting at 0)
    model_params: ""         # NAO model YAML (limits); "" = params/nao.yaml
    sched_priority: 0        # 0: normal scheduler; 1..99: SCHED_FIFO (wpg demo --realtime: 30)
    commander: ""            # the node whose /joint_commands are executed ("": any one; wpg demo:
                             # pik_stage2); a second publisher, or another node, is a fault
    # initial posture, contract joint order (RHipYawPitch ... LElbowRoll), rad; clamped to limits
    initial_posture: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                      0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                      0.0, 0.0,
                      0.0, 0.0, 0.0, 0.0,
                      0.0, 0.0, 0.0, 0.0]
# descriptors: not a node. The description and range (inclusive) or choices of every parameter
# above (wpg_ros.runtime.parameters): a bad value is refused at start-up with a message naming it.
descriptors:
  ros__parameters:
    period: {description: "T (s): one tick; simulated time advances by T per tick", range: [1.0e-4, 1.0]}
    watchdog_periods: {description: "no command for this many periods: hold the last safe posture, WARN", range: [1, 100000]}
    backend: {description: "what executes the commands", choices: [kinematic, mujoco, lola]}
    disturbance: {description: "backend mujoco: a disturbance file (pushes, latency, kp_scale, slope, noise, friction); '' = none"}
    lola_socket: {description: "backend lola: path of LoLA's unix stream socket (retried until LoLA is up)"}
    mode: {description: "lockstep: tick k+1 waits for the command of tick k; realtime: a wall-clock timer", choices: [lockstep, realtime]}
    publish_clock: {description: "publish /clock (simulated time k T, starting at 0)"}
    model_params: {description: "NAO model YAML (limits); '' = params/nao.yaml"}
    sched_priority: {description: "0: normal scheduler; 1..99: SCHED_FIFO at this priority", range: [0, 99]}
    commander: {description: "the one node whose /joint_commands are executed; '' = any single publisher"}
    initial_posture: {description: "the 22 joint angles (rad, interface order) the robot starts at; clamped to the limits"}
