name: arlayout-floor-synth
model: floor.onnx
task: floor probability (binary)
input:
  size_wh:
  - 256
  - 192
  color_order: RGB
  layout: NCHW
  scale: 0.00392156862745098
  mean:
  - 0.485
  - 0.456
  - 0.406
  std:
  - 0.229
  - 0.224
  - 0.225
  name: image
output:
  kind: probability
  floor_classes:
  - 0
  name: floor_prob
flip_average: true
provenance: 'trained by arlayout (python -m models.training.train_floor) from scratch
  on its own synthetic renders (pipeline.synthroom, domain randomised; the third stage
  adds recipe v3: tiled walls, polished floors mirroring the room and its ceiling
  lights, pale floors, dark walls) and, from the second stage on, pictures with no
  floor (wall crops of those renders and scikit-image''s bundled photographs); no
  external data or weights'
licence: same as arlayout
training:
  stages:
  - command: python -m models.training.train_floor --n-train 2400 --n-heldout 100
      --minutes 32 --batch 8 --p-half 0.75 --out models/floor.onnx --cache /tmp/arlayout_floor
    stopped: stopped by hand at step 1225 (1760 s of training, during the cosine decay,
      lr about 0.06 x max) to meet a deadline; exported from the step-1225 checkpoint
      with --export-checkpoint
    steps: 1225
    batch: 8
    lr_max: 0.004
    seconds: 1760
    threads: 2
    seed: 0
    p_half_resolution: 0.75
    final_loss_approx: 0.43
    machine: 2 shared CPU cores (load 7-12 from other jobs), torch 2.13 CPU
  - command: python -m models.training.train_floor --n-train 2400 --n-heldout 100
      --minutes 75 --batch 8 --p-half 0.75 --lr 0.002 --seed 1 --threads 1 --init
      FIRST_STAGE.pt --p-negative 0.15 --out models/floor.onnx --cache /tmp/arlayout_floor
    init: the first stage's weights at its step 1225 (FIRST_STAGE.pt)
    steps: 19700
    batch: 8
    lr_max: 0.002
    seconds: 4500.1
    threads: 1
    seed: 1
    p_half_resolution: 0.75
    final_loss: 0.1717
    p_negative: 0.15
    negatives:
      n: 221
      photos:
      - astronaut
      - camera
      - chelsea
      - coffee
      - rocket
      - horse
      - hubble_deep_field
      - clock
      - coins
      - immunohistochemistry
      - moon
      - page
      - text
      - colorwheel
      kinds: wall crops of the training renders + scikit-image photographs
    machine: 2 shared CPU cores (load 1-8 from other jobs; nice 19), torch 2.13 CPU
  - command: python -m models.training.train_floor --n-train 2400 --extra-data v3:3600
      --minutes 60 --batch 8 --p-half 0.75 --lr 0.001 --seed 3 --threads 2 --init-onnx
      models/floor.onnx --p-negative 0.15 --out STAGE3/floor.onnx --cache /tmp/arlayout_floor
    init: the second stage's weights, read back from its models/floor.onnx (--init-onnx)
    exported: 'from the checkpoint of step about 25150 (saved every 25 steps; copied
      at 2790 s of the 3600 s run) with --export-checkpoint. The run ended at step
      32069 with the same held-out IoU (0.926 from its checkpoint) but kept only 65
      % of IMG_0214''s floor below the far wall (the step-25150 weights keep 99.7
      %); checkpoints at steps 14100 and 19600 had 0.92 and 0.90 held-out and 99 %
      and 65 % on IMG_0214. Choosing among checkpoints of equal held-out IoU by the
      birdseye photos makes them part of the selection: their figures are not an independent
      test of this stage'
    steps: 25150
    batch: 8
    lr_max: 0.001
    seconds: 2790
    threads: 2
    seed: 3
    p_half_resolution: 0.75
    p_negative: 0.15
    negatives:
      n: 209
      kinds: wall crops of the training renders + scikit-image photographs
    data:
      train_renders: 6000
      heldout_renders: 100
      extra_renders: &id001
        v3:
          n: 3600
          first_seed: 1200000
          recipe:
            p_tiled_wall: 0.3
            p_photo_wall: 0.3
            max_clutter: 10
            p_mirror_floor: 0.4
            p_pale_floor: 0.35
            p_dark_wall: 0.15
      train_seeds: 1000000..1002399
      heldout_seeds: 9000000..9000099
      render_size_wh:
      - 256
      - 192
      floor_fraction: 0.5425
      data_seconds: 17.4
    machine: 2 CPU cores, nothing else running, torch 2.13 CPU
  steps: 46075
  batch: 8
  optimizer: AdamW (weight decay 1e-4), warm-up 20 steps then time-based cosine
  loss: BCE + 0.5 soft Dice
  seconds: 9050.1
  data:
    train_renders: 2400
    heldout_renders: 100
    train_seeds: 1000000..1002399
    heldout_seeds: 9000000..9000099
    render_size_wh:
    - 256
    - 192
    floor_fraction: 0.567
    data_seconds: 660
    generator: models.training.data (pipeline.synthroom + randomize_room_spec), 2
      processes in parallel
    extra_renders_stage3: *id001
  parameters: 165521
  onnx_bytes: 667273
  onnx_max_abs_diff_vs_torch: 6.109476089477539e-06
  opset: 17
metrics:
  synthetic_heldout_iou_mean_model_only: 0.9258
  synthetic_heldout_iou_median_model_only: 0.9682
  synthetic_heldout_n: 100
  second_stage_synthetic_heldout_iou_mean_model_only: 0.894
  first_stage_synthetic_heldout_iou_mean_model_only: 0.787
  bench_segment:
    command: python bench/segment.py --n 100 --size 640x480
    measured_utc: '2026-12-14T17:08:08Z'
    synthetic_render_size_wh:
    - 640
    - 480
    synthetic priors | onnx:
      iou_mean: 0.9383
      n: 100
      ms_per_image: 10.1
    synthetic no priors | onnx:
      iou_mean: 0.9291
      n: 100
      ms_per_image: 10.5
    synthetic priors | grabcut:
      iou_mean: 0.7936
      n: 100
      ms_per_image: 248.5
    synthetic no priors | grabcut:
      iou_mean: 0.6968
      n: 100
      ms_per_image: 820.1
    synthetic priors | auto:
      iou_mean: 0.9519
      n: 100
      ms_per_image: 188.4
    synthetic no priors | auto:
      iou_mean: 0.94
      n: 100
      ms_per_image: 184.0
    hypersim (no board) | onnx:
      iou_mean: 0.2465
      n: 1
      ms_per_image: 24.7
    hypersim (no board) | grabcut:
      iou_mean: 0.1869
      n: 1
      ms_per_image: 1632.9
    hypersim (no board) | auto:
      iou_mean: 0.3705
      n: 1
      ms_per_image: 2531.1
    no-floor | onnx:
      floor_fraction_max: 0.3443
      n: 4
    no-floor | grabcut:
      floor_fraction_max: 0.5129
      n: 4
    no-floor | auto:
      floor_fraction_max: 0.4637
      n: 4
    stage-12MP (auto, priors) | auto:
      iou_mean: 0.9947
      n: 1
      ms_per_image: 426.8
limitations: 'Trained on 6000 synthetic renders (plus about 220 pictures with no floor)
  for 46075 CPU steps in three stages on a 2-core machine: it meets the issue''s held-out
  target, not its real-photo ones. bench/segment.py (the runner averages the photo
  and its mirror image, flip_average): held-out synthetic IoU (100 renders, 640x480)
  onnx 0.938, auto 0.952 with priors (median 0.993; the mask keeps all the floor found
  when there are priors, only its largest region without: models.grabcut.resolve_keep),
  GrabCut alone 0.79. Real photos: the Hypersim bathroom IoU 0.37 with auto (tiled
  walls and windows taken for floor); the outdoor ADE20K frames and the NYUv2 frame
  get 13-34 % ''floor'' from the model and 16-46 % with auto (target < 2 %). On the
  book''s IMG_0214 and IMG_0217 auto keeps the glossy pale lab floor (99.7 % and 100
  % of the floor below the far wall) but this stage was chosen among checkpoints partly
  on those two photos (training.stages[2].exported). Use auto (which checks the model
  against the board''s priors and falls back to GrabCut) and prefer a board; a better
  model can be dropped in with --segmenter-model.'
created_utc: '2026-12-14T08:09:09Z'
