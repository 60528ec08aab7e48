"""The entity layout of a mission recording: where
:class:`~simgesture.viz.recorder.MissionRecorder` writes each kind of data (documentation only).

Entity layout (all temporal data on ``sim_time``; *static* = timeless)::

    world/floor                     static  LineStrips3D  arena floor outline
    world/walls                     static  Boxes3D       boundary walls (north/south/east/west)
    world/obstacles/<name>          static  Boxes3D (yawed) or Cylinders3D
    world/goals/<name>              static  Ellipsoids3D  goal sphere (reach radius)
    world/current_goal                      Ellipsoids3D  the goal worked on (gold); empty
                                                          once every goal is done
    mission/goal                            TextLog       "next goal: <name>" as it changes
    world/pads/<name>               static  Cylinders3D   landing pad disc
    world/geofence                  static  Boxes3D       geofence (wireframe)
    world/operator                  static  Capsules3D + Arrows3D  operator and heading
    world/trajectory                        LineStrips3D  trail pieces (blueprint shows all up
                                                          to the time cursor)
    vehicle                                 Transform3D   vehicle pose (translation, quaternion)
    vehicle/body                    static  Boxes3D + Arrows3D  body (labelled "vehicle") and
                                                          heading (vehicle frame)
    follow                                  Transform3D   the vehicle's position and heading,
                                                          no roll or pitch: the Follow view's
                                                          frame
    operator/skeleton                       LineStrips3D  arm bones, world frame
    operator/joints                         Points3D      arm joints, world frame
    sensors/<device>/<modality>/<column>    Scalars       e.g. sensors/watch_left/acc/x, line
                                                          "acc x (g)"
    recognition/scores/<class>              Scalars       class scores (CLASS_PALETTE colours)
    recognition/classes             static  TextDocument  the colour of each class
    recognition/decided/<class>             Scalars       decisions: points at the decided
                                                          class's score, in its colour
    recognition/llr/<stream>                Scalars       at each decision, the decided class's
                                                          LLR from the modality (points)
    recognition/contribution                TextDocument  the last decision's class and its
                                                          LLR per modality, largest first
    recognition/attention                   Tensor        modality attention (query x key)
    recognition/streams             static  TextDocument  the order of the modalities
    recognition/decisions                   TextLog       accepted gesture decisions and
                                                          their confidence
    teleop/events                           TextLog       accepted (INFO) / rejected (WARN) /
                                                          ignored (DEBUG) commands + reason
    teleop/setpoints/linear/<name>          Scalars       velocity set-points in m/s
    teleop/setpoints/angular/<name>         Scalars       ... in rad/s (line "yaw_rate (rad/s)")
    teleop/state                            TextLog       state-machine transitions "A -> B"
    score/<term>                            Scalars       mission score terms
    camera/onboard                          EncodedImage  onboard camera frame (JPEG)
    camera/photos                           EncodedImage  photo taken (PNG, lossless)
    camera/photo_log                        TextLog       "photo <name>"

Each scalar entity carries a static ``SeriesLines`` naming its line (``SeriesPoints`` for the
decisions and the decided class's LLRs). The stream id of a sensor stream is
``"<device>.<modality>"`` (``"watch_left.acc"``). The blueprint (viewer layout) is in
:mod:`simgesture.viz.blueprint`.
"""
