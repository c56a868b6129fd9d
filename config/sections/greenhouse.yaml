# The demo greenhouse: four sweet-pepper containers in four slots, one of each NRCS texture
# group. Positions in the greenhouse frame, metres; the UGV drives between them (iwm_ugv) and
# the world starts from these specs (iwm_sim). Field capacity and wilting point default to the
# texture's typical values (FAO-56 Table 19) when not given.
greenhouse:
  layout:
    workstation: [0.0, 0.0]
    ugv_home: [0.0, -1.0]
    slots:
      A1: [3.0, 2.0]
      A2: [3.0, 4.0]
      B1: [6.0, 2.0]
      B2: [6.0, 4.0]
  containers:
    - {id: pepper-01, slot: A1, texture: medium, planted_day: -40}
    - {id: pepper-02, slot: A2, texture: moderately_coarse, planted_day: -40}
    - {id: pepper-03, slot: B1, texture: fine, planted_day: -30}
    - {id: pepper-04, slot: B2, texture: coarse, planted_day: -30, root_depth_m: 0.14}
