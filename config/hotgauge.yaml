# hotgauge configuration. Every key is listed with its unit (also in its name), its
# accepted range and its meaning; docs/configuration.md is the full reference.
# Validate with `hotgauge check-config FILE`; `hotgauge print-config FILE` shows the
# effective config with every default filled in.

version: 1                              # required, [1, 1]: layout version of the file; this build reads 1

# The measuring station as built: the calibration board and the two heights it is laid at.
station:
  low_board_height_mm: 0                # mm, [-100000, 100000]: board surface height in the low position, in the plant's datum
  high_board_height_mm: 500             # mm, [-100000, 100000]: board surface height in the high position; must exceed the low one
  camera_height_mm: 0                   # mm, [-100000, 100000]: plant height of the cameras' optical centres, checked by hotgauge calibrate; 0 = not checked
  bar_direction_deg: -1                 # deg, [-1, 180]: the bar's direction, from the low board's x axis counter-clockwise as the cameras see it (the calibrated world's x/y plane), mod 180; hotgauge calibrate warns when the station measures the diameter poorly there; -1 = not given
  calibration_file: ""                  # text: the station's calibration (hotgauge calibrate); empty in synthetic mode: calibrated from the rendered shots
  state_dir: ""                         # text: where the PLC's setpoints are kept over restarts; empty = $STATE_DIRECTORY or /var/lib/hotgauge
  state_dir_mode: required              # one of required, optional: required = hotgauged exits 73 at start when the state dir cannot be written; optional = it starts with status bit 10 set and the PLC's setpoints apply without being kept over a restart
  # The calibration checkerboard, counted in inner corners as OpenCV's pattern size is (10 x 7
  # squares have 9 x 6 inner corners). The synthetic scene uses the same board.
  board:
    inner_corners_x_count: 9            # [2, 100]: inner corners along the board's x side
    inner_corners_y_count: 6            # [2, 100]: inner corners along the board's y side
    square_mm: 80                       # mm, [1, 1000]: side of one square
    margin_mm: 60                       # mm, [0, 1000]: white border around the squares (the corner detector needs it)

# The two real cameras.
cameras:
  # The left camera, the reference the right one is registered onto.
  left:
    width_px: 0                         # px, [0, 65535]: image width; 0 = take it from the images
    height_px: 0                        # px, [0, 65535]: image height; 0 = take it from the images
    response_gamma_exponent: 1          # [1, 3]: the camera's response curve, undone before any edge model: 1 = linear, ~2.2 = consumer camera
    device_path: /dev/video0            # text: V4L2 device node (source.camera_mode v4l2)
    pixel_format_mode: GREY             # one of GREY, Y16, YUYV, MJPG: V4L2 pixel format asked for; a driver granting another is refused
    frame_rate_hz: 0                    # Hz, [0, 1000]: frame rate asked for; 0 = the driver's
    exposure_us: 0                      # us, [0, 10000000]: exposure time (V4L2 absolute exposure, 100 us steps); 0 = leave the driver's
    gain_count: -1                      # [-1, 1000000]: analogue gain in the driver's units; -1 = leave it
    buffer_count: 4                     # [2, 32]: mmap buffers queued to the driver
    # Optional fixed intrinsics (OpenCV's pinhole and distortion model) instead of calibrated ones.
    # When the block is present fx_px, fy_px, cx_px and cy_px are required.
    # intrinsics:
      # fx_px: 2000                     # required, px, (0, 100000]: focal length along x
      # fy_px: 2000                     # required, px, (0, 100000]: focal length along y
      # cx_px: 1351.5                   # required, px, [0, 65535]: principal point, x; inside the image when width_px is given
      # cy_px: 759.5                    # required, px, [0, 65535]: principal point, y; inside the image when height_px is given
      # k1: 0                           # [-2, 2]: radial distortion coefficient (OpenCV)
      # k2: 0                           # [-2, 2]: radial distortion coefficient (OpenCV)
      # p1: 0                           # [-0.1, 0.1]: tangential distortion coefficient (OpenCV)
      # p2: 0                           # [-0.1, 0.1]: tangential distortion coefficient (OpenCV)
      # k3: 0                           # [-2, 2]: radial distortion coefficient (OpenCV)
  # The right camera.
  right:
    width_px: 0                         # px, [0, 65535]: image width; 0 = take it from the images
    height_px: 0                        # px, [0, 65535]: image height; 0 = take it from the images
    response_gamma_exponent: 1          # [1, 3]: the camera's response curve, undone before any edge model: 1 = linear, ~2.2 = consumer camera
    device_path: /dev/video1            # text: V4L2 device node (source.camera_mode v4l2)
    pixel_format_mode: GREY             # one of GREY, Y16, YUYV, MJPG: V4L2 pixel format asked for; a driver granting another is refused
    frame_rate_hz: 0                    # Hz, [0, 1000]: frame rate asked for; 0 = the driver's
    exposure_us: 0                      # us, [0, 10000000]: exposure time (V4L2 absolute exposure, 100 us steps); 0 = leave the driver's
    gain_count: -1                      # [-1, 1000000]: analogue gain in the driver's units; -1 = leave it
    buffer_count: 4                     # [2, 32]: mmap buffers queued to the driver
    # Optional fixed intrinsics (OpenCV's pinhole and distortion model) instead of calibrated ones.
    # When the block is present fx_px, fy_px, cx_px and cy_px are required.
    # intrinsics:
      # fx_px: 2000                     # required, px, (0, 100000]: focal length along x
      # fy_px: 2000                     # required, px, (0, 100000]: focal length along y
      # cx_px: 1351.5                   # required, px, [0, 65535]: principal point, x; inside the image when width_px is given
      # cy_px: 759.5                    # required, px, [0, 65535]: principal point, y; inside the image when height_px is given
      # k1: 0                           # [-2, 2]: radial distortion coefficient (OpenCV)
      # k2: 0                           # [-2, 2]: radial distortion coefficient (OpenCV)
      # p1: 0                           # [-0.1, 0.1]: tangential distortion coefficient (OpenCV)
      # p2: 0                           # [-0.1, 0.1]: tangential distortion coefficient (OpenCV)
      # k3: 0                           # [-2, 2]: radial distortion coefficient (OpenCV)

# The synthetic scene that `hotgauge synth` renders. World frame: millimetres, z up, the plant's
# datum; its board and board heights are the station's.
synthetic:
  seed: 1                               # [0, 4294967295]: seed of every random draw (noise, jitter, steam, drops): same seed, same recording
  # The synthetic left camera: pose and optics.
  left_camera:
    position_x_mm: -1250                # mm, [-100000, 100000]: optical centre, x
    position_y_mm: 0                    # mm, [-100000, 100000]: optical centre, y
    position_z_mm: 5000                 # mm, [-100000, 100000]: optical centre, z (height); must be above the bar and the high board
    look_at_x_mm: 0                     # mm, [-100000, 100000]: a point on the optical axis, x
    look_at_y_mm: 0                     # mm, [-100000, 100000]: a point on the optical axis, y
    look_at_z_mm: 250                   # mm, [-100000, 100000]: a point on the optical axis, z
    roll_deg: 0                         # deg, [-180, 180]: rotation about the optical axis
    width_px: 2704                      # px, [16, 16384]: image width
    height_px: 1520                     # px, [16, 16384]: image height
    focal_px: 2000                      # px, [10, 100000]: focal length (square pixels)
    principal_offset_x_px: 0            # px, [-8192, 8192]: principal point right of the image centre; must stay inside the image
    principal_offset_y_px: 0            # px, [-8192, 8192]: principal point below the image centre; must stay inside the image
    k1: -0.05                           # [-2, 2]: radial distortion coefficient (OpenCV)
    k2: 0.01                            # [-2, 2]: radial distortion coefficient (OpenCV)
    p1: 0.0004                          # [-0.1, 0.1]: tangential distortion coefficient (OpenCV)
    p2: -0.0003                         # [-0.1, 0.1]: tangential distortion coefficient (OpenCV)
    k3: 0                               # [-2, 2]: radial distortion coefficient (OpenCV)
  # The synthetic right camera: pose and optics.
  right_camera:
    position_x_mm: 1250                 # mm, [-100000, 100000]: optical centre, x
    position_y_mm: 0                    # mm, [-100000, 100000]: optical centre, y
    position_z_mm: 5000                 # mm, [-100000, 100000]: optical centre, z (height); must be above the bar and the high board
    look_at_x_mm: 0                     # mm, [-100000, 100000]: a point on the optical axis, x
    look_at_y_mm: 0                     # mm, [-100000, 100000]: a point on the optical axis, y
    look_at_z_mm: 250                   # mm, [-100000, 100000]: a point on the optical axis, z
    roll_deg: 0                         # deg, [-180, 180]: rotation about the optical axis
    width_px: 2704                      # px, [16, 16384]: image width
    height_px: 1520                     # px, [16, 16384]: image height
    focal_px: 2000                      # px, [10, 100000]: focal length (square pixels)
    principal_offset_x_px: 0            # px, [-8192, 8192]: principal point right of the image centre; must stay inside the image
    principal_offset_y_px: 0            # px, [-8192, 8192]: principal point below the image centre; must stay inside the image
    k1: -0.05                           # [-2, 2]: radial distortion coefficient (OpenCV)
    k2: 0.01                            # [-2, 2]: radial distortion coefficient (OpenCV)
    p1: 0.0004                          # [-0.1, 0.1]: tangential distortion coefficient (OpenCV)
    p2: -0.0003                         # [-0.1, 0.1]: tangential distortion coefficient (OpenCV)
    k3: 0                               # [-2, 2]: radial distortion coefficient (OpenCV)
  # The glowing round bar. It lies horizontally; its axis passes through (axis_x_mm, axis_y_mm,
  # height_mm) with direction (sin yaw, cos yaw, 0).
  bar:
    diameter_mm: 190                    # mm, [1, 2000]: bar diameter
    taper_mm_per_m: 0                   # mm/m, [-100, 100]: diameter change per metre along the axis, towards the head
    axis_x_mm: 0                        # mm, [-100000, 100000]: a point of the axis, x
    axis_y_mm: 0                        # mm, [-100000, 100000]: a point of the axis, y
    height_mm: 250                      # mm, [-100000, 100000]: axis height; the bar's underside must be above the floor
    yaw_deg: 0                          # deg, [-180, 180]: axis direction; 0 is along world +y
    length_mm: 20000                    # mm, (0, 1000000]: bar length
    head_start_mm: 1000000000           # mm, [-1000000000000, 1000000000000]: axial position of the head at t = 0 (huge: the head never shows)
    speed_mm_per_s: 0                   # mm/s, [-100000, 100000]: axial speed; moves the head and the surface texture
    lateral_jitter_mm: 0                # mm, [0, 1000]: amplitude of smooth random motion across the axis
    height_jitter_mm: 0                 # mm, [0, 1000]: amplitude of smooth random motion up and down
    jitter_period_s: 0.5                # s, (0, 1000]: correlation time of the jitter
    radiance_fraction: 0.8              # [0, 4]: linear radiance of the bar as a fraction of sensor full scale
    limb_darkening_coefficient: 0.3     # [0, 1]: u in L = L0 (1 - u (1 - cos(emission angle)))
    scale_contrast_fraction: 0.08       # [0, 1]: relative amplitude of the surface scale texture
    scale_size_mm: 25                   # mm, (0, 10000]: characteristic size of scale patches
    absent_fraction: 0                  # [0, 1]: fraction of frames with no bar in view (gaps between bars)
  # The roller table under the bar, lit by the bar's glow.
  floor:
    z_mm: -200                          # mm, [-100000, 100000]: height of the floor plane
    radiance_fraction: 0.04             # [0, 4]: ambient radiance as a fraction of full scale
    glow_fraction: 0.12                 # [0, 4]: extra radiance next to the bar, as a fraction of full scale
    glow_falloff_mm: 400                # mm, (0, 100000]: distance from the bar over which the glow halves
    roller_pitch_mm: 1000               # mm, (0, 100000]: distance between rollers along the table
    roller_width_mm: 250                # mm, [0, 100000]: width of one roller; at most the pitch
    roller_radiance_fraction: 0.07      # [0, 4]: radiance of the rollers as a fraction of full scale
  # Steam or scale clouds between the cameras and the bar.
  steam:
    blob_count: 0                       # [0, 1000]: clouds drawn in each frame; 0 = none
    radius_mm: 60                       # mm, (0, 100000]: radius of one cloud
    opacity_fraction: 0.7               # [0, 1]: opacity at a cloud's centre
    radiance_fraction: 0.3              # [0, 4]: radiance of a cloud as a fraction of full scale
  # The image sensor and optics shared by both synthetic cameras.
  sensor:
    bit_depth_bits: 8                   # bits, [8, 16]: pixel depth: 8 or 16
    blur_sigma_px: 1                    # px, [0, 50]: Gaussian optics blur, applied to linear radiance
    exposure_gain_coefficient: 1        # (0, 1000]: multiplies radiance; above 1 / bar radiance the bar saturates
    full_well_electrons: 10000          # electrons, [0, 10000000]: full-well capacity, which sets the shot noise; 0 disables it
    read_noise_fraction: 0.002          # [0, 1]: read noise as a fraction of full scale; 0 disables it
    gamma_exponent: 1                   # [1, 3]: response exponent: 1 = linear machine-vision camera, 2.2 = consumer camera
    supersampling_count: 8              # [1, 32]: samples per pixel side on silhouette and board edges
  # Frame timing of the two synthetic cameras; the left one is the reference.
  timing:
    fps_hz: 30                          # Hz, (0, 1000]: frame rate of the left camera
    frame_count: 60                     # [1, 1000000]: left frames to render
    right_offset_ms: 4                  # ms, [-1000, 1000]: right exposure relative to the left one; less than one frame period
    right_drift_ppm: 50                 # ppm, [-10000, 10000]: relative error of the right camera's frame period
    drop_fraction: 0                    # [0, 0.5): probability that a camera drops a frame
    timestamp_jitter_us: 100            # us, [0, 100000]: noise of the kernel timestamps
    start_ns: 1000000000                # ns, [0, 1000000000000000000]: monotonic-clock timestamp of the first left frame
  # The calibration shots: hand-held board views for the intrinsics, and the board laid at the
  # station's low and high heights.
  calibration_shots:
    intrinsic_view_count: 14            # [3, 200]: board poses per camera for the intrinsics
    intrinsic_distance_mm: 2200         # mm, (0, 100000]: typical distance of the hand-held board from the camera
    board_centre_x_mm: 0                # mm, [-100000, 100000]: where the laid board's centre is, x (the bar's place)
    board_centre_y_mm: 0                # mm, [-100000, 100000]: where the laid board's centre is, y
    board_yaw_deg: 0                    # deg, [-180, 180]: rotation of the laid board about z
    ambient_radiance_fraction: 0.5      # [0, 4]: illumination of the board shots as a fraction of full scale

# How each frame pair is measured (docs/accuracy.md).
measurement:
  board_interpolation_mode: exact       # one of exact, image: virtual boards: exact = the board's 3-D pose interpolated; image = the paper's corner interpolation
  virtual_board_count: 41               # [3, 1001]: virtual boards cached at start, from a little below the low board to a little above the high one
  test_band_half_px: 60                 # px, [4, 2000]: half length along the bar of the registration test band (the paper's P_re)
  measure_half_length_mm: 400           # mm, [20, 100000]: profiles within this distance of the measuring section are used
  profile_spacing_px: 12                # px, [1, 1000]: distance between profiles across the bar
  max_profile_count: 160                # [4, 10000]: profiles per camera and frame at most
  min_profile_count: 8                  # [3, 10000]: clean profiles a camera must give at the measuring section for a valid diameter
  edge_sigma_guess_px: 1                # px, [0.3, 4]: expected optics blur; used as is where saturation hides it
  clip_level_fraction: 0.995            # [0.5, 1]: samples at or above this fraction of full scale are treated as saturated
  min_contrast_fraction: 0.08           # [0.001, 1]: bar minus background, as a fraction of full scale, below which there is no bar
  max_residual_mm: 0.8                  # mm, (0, 1000]: the two cameras' silhouettes may disagree this much before a pair is not valid
  max_diameter_sigma_mm: 0.25           # mm, (0, 1000]: a pair whose diameter uncertainty (1 sigma) is larger is not valid: the cameras' geometry (a baseline near the bar's direction) or its profiles cannot fix the diameter
  min_abs_qr_percent: 20                # %, [0, 100]: registration quality |Q_R| below which the planar branch gives no planar diameter (NaN); validity does not use it
  srf_model_file: ""                    # text: structured random forest model (OpenCV ximgproc, .yml.gz) whose edge map locates the edges in the fused band (the paper's edge step, planar diameter); empty = the model-fitted edge locator; a missing or bad file stops start-up
  planar_mode: on                       # one of on, off: the paper's planar branch (registration, fusion, planar diameter and Q_R in the CSV), run behind the registers on its own threads; off = the true diameter alone

# Pairing the two cameras' frames by timestamp.
pairing:
  tolerance_ms: 0                       # ms, [0, 10000]: largest timestamp difference of a pair; 0 = half the left camera's frame period
  max_wait_ms: 0                        # ms, [0, 10000]: a frame waits at most this long for its partner; 0 = four left frame periods

# Where the daemon's frames come from (hotgauged; the offline tool reads recordings).
source:
  camera_mode: synthetic                # one of v4l2, replay, synthetic: v4l2 = the live cameras of cameras.*; replay = a recording; synthetic = the scene of synthetic.* rendered live
  replay_dir: ""                        # text: recording folder replayed in replay mode (docs/formats.md)
  replay_loop_mode: once                # one of once, loop: once = stop at its end; loop = start again
  replay_pace_mode: recorded            # one of recorded, max: recorded = at its timestamps, dropping what cannot be measured; max = every pair, as fast as measured
  replay_decode_mode: each              # one of each, preload: each = decode every frame as it is replayed; preload = decode them all into memory at start (a 2.7K PNG takes longer to decode than a frame period)

# The PLC interface: Modbus TCP server and client push (docs/registers.md).
plc:
  listen_address: "127.0.0.1:1502"      # text: ADDR:PORT the Modbus TCP server listens on (a plant: its own interface, port 502); empty = no server
  unit_id: 1                            # [0, 255]: Modbus unit id answered (and 0xFF, the TCP guide's non-significant value); requests for others are ignored
  word_order_mode: ABCD                 # one of ABCD, CDAB, BADC, DCBA: order of the two registers and their bytes in every 32-bit value; ABCD = high word first
  max_client_count: 16                  # [1, 256]: concurrent Modbus connections; at the cap the one idle longest gives way
  idle_timeout_s: 60                    # s, [1, 86400]: a silent connection is closed after this
  push_address: ""                      # text: HOST:PORT of a PLC whose holding registers get registers 0-19 of the measurement block (FC 16; the map version 3 block: 20-23 are not pushed); empty = off
  push_unit_id: 1                       # [0, 255]: unit id of the PLC written to
  push_first_register: 0                # [0, 65515]: first holding register in the PLC that gets register 0 of the block
  push_period_ms: 100                   # ms, [10, 60000]: how often the block is written

# The product's tolerance until the PLC writes its setpoints (registers 100-108), and the alarms.
tolerance:
  nominal_mm: 190                       # mm, (0, 5000]: nominal diameter
  tolerance_minus_mm: 1                 # mm, [0, 1000]: allowed below nominal
  tolerance_plus_mm: 1                  # mm, [0, 1000]: allowed above nominal
  warning_fraction: 0.8                 # [0, 1]: the warning band starts at this fraction of the tolerance
  product_id: 0                         # [0, 65535]: product number shown until the PLC sets one
  debounce_count: 3                     # [1, 1000]: consecutive valid measurements beyond a limit to raise an alarm (and inside it to clear one)
  hysteresis_fraction: 0.1              # [0, 1]: of the tolerance: how far inside its limit a measurement must be to clear an alarm
  latch_mode: unlatched                 # one of unlatched, latched: latched = alarms stay until acknowledged (register 109); unlatched = they clear by themselves
  sigma_rule_mode: off                  # one of on, off: on = a valid diameter whose uncertainty (registers 20-21) exceeds a quarter of the smaller tolerance in force (the PLC's setpoints, else these) is published not valid; off = only measurement.max_diameter_sigma_mm limits it

# Statistics of each bar going through (registers 12-18).
bar_statistics:
  start_count: 3                        # [1, 1000]: consecutive pairs with a bar in view that start a bar
  end_count: 5                          # [1, 1000]: consecutive pairs without one that end it
  head_exclusion_s: 1                   # s, [0, 3600]: diameters this long after the bar appears are not counted (a head length at the line speed)
  tail_exclusion_s: 1                   # s, [0, 3600]: nor this long before it leaves

# What the daemon writes besides its registers.
output:
  csv_file: ""                          # text: every published measurement appended as a CSV row (docs/formats.md); empty = none
  csv_max_mb: 100                       # MB, [0, 1000000]: past this size the CSV is renamed FILE.1 (FILE.1 to FILE.2, ...) and a new one begun with the header; 0 = never (about 200 MB a day at 30 pairs/s)
  csv_keep_count: 10                    # [1, 1000]: rotated CSV files kept (FILE.1 newest); older ones are removed

# hotgauged as a system service (docs/operations.md).
service:
  camera_wait_s: 20                     # s, [0, 3600]: start-up waits this long for both cameras before reporting ready, degraded; 0 = do not wait

# Log output.
logging:
  level: info                           # one of trace, debug, info, warn, error, critical, off: least severe message written
