# How the sensors sit on the vehicle, and the site's map origin. Read by pitseg sim, map build,
# run and pitsegd. Frames: vehicle = +x forward, +y left, +z up, origin on the ground under the
# rear axle; lidar = M1 sensor frame (+x out of the window, +z up); INS = CGI-610 device frame
# (X right, Y forward, Z up). Rotations are roll, pitch, yaw in degrees, applied as
# R = Rz(yaw) * Ry(pitch) * Rx(roll) (positive pitch tilts +x down).
origin:                      # local ENU origin of the site (WGS-84)
  latitude_deg: -23.3600
  longitude_deg: 119.7300
  height_m: 600.0            # ellipsoidal height
lidar:                       # vehicle <- lidar
  translation_m: [4.0, 0.0, 3.5]
  rotation_rpy_deg: [0.0, 10.0, 0.0]
ins:                         # vehicle <- INS output reference point
  translation_m: [1.5, 0.0, 2.0]
  rotation_rpy_deg: [0.0, 0.0, 0.0]   # residual from the nominal mount (device Y forward, X right)
nav:
  leap_seconds: 18           # UTC = GPS - leap seconds
  altitude_datum: ellipsoidal  # ellipsoidal | msl (GPCHC's datum is unconfirmed, spec 3.5)
  geoid_separation_m: 0.0    # N, used when altitude_datum is msl: h = H + N
