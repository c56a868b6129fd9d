# The demo greenhouse: four sweet-pepper containers in four slots, one of each NRCS texture
# group. Positions in the greenhouse frame, metres; the UGV drives between them (iwm_ugv) and
# the world starts from these specs (iwm_sim). Field capacity and wilting point default to the
# texture's typical values (FAO-56 Table 19) when not given. planted_day: the crop's age, so
# its plant's size (sim.plant.*): planted three and four weeks before day 0, the plants still
# leave the probe a path (cover 0.2-0.4); by 40 days some canopies close over the pot and a
# visit says no_clear_path (docs/multiview.md).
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
    - {id: pepper-01, slot: A1, texture: medium, planted_day: -28}
    - {id: pepper-02, slot: A2, texture: moderately_coarse, planted_day: -28}
    - {id: pepper-03, slot: B1, texture: fine, planted_day: -21}
    - {id: pepper-04, slot: B2, texture: coarse, planted_day: -21, root_depth_m: 0.14}
