"""Write tests/data/vision_camera.bag: a short recording of a RealSense-style camera in ROS topics.

Six frames at 15 Hz of a real photograph of a person (scikit-image's astronaut, letterboxed to
640x480, panning slowly) as /camera/color/image_raw/compressed (jpeg), a constant 1.5 m depth plane
as /camera/aligned_depth_to_color/image_raw/compressedDepth (image_transport's PNG layout: a 12-byte
header, then a 16-bit PNG in mm) and /camera/color/camera_info, written with the `rosbags` library.
Run: .venv/bin/python tests/data/make_vision_image_bag.py
"""

import os
import struct
import sys

import cv2
import numpy as np
import skimage.data
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from telemoma.devices.vision.camera import Intrinsics
from telemoma.devices.vision.filesource import letterbox

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "vision_camera.bag")
T0 = 1_700_000_000.0
DEPTH_MM = 1500


def main() -> int:
    ts = get_typestore(Stores.ROS1_NOETIC)
    Compressed = ts.types["sensor_msgs/msg/CompressedImage"]
    Info = ts.types["sensor_msgs/msg/CameraInfo"]
    Roi = ts.types["sensor_msgs/msg/RegionOfInterest"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    base = letterbox(skimage.data.astronaut(), 640, 480)
    k = Intrinsics.from_fov(640, 480)
    ok, depth_png = cv2.imencode(".png", np.full((480, 640), DEPTH_MM, np.uint16))
    assert ok
    depth_data = struct.pack("<iff", 0, 0.0, 0.0) + depth_png.tobytes()  # compressedDepth header + PNG
    if os.path.exists(OUT):
        os.remove(OUT)
    with Writer(OUT) as w:
        c_color = w.add_connection("/camera/color/image_raw/compressed", Compressed.__msgtype__, typestore=ts)
        c_depth = w.add_connection("/camera/aligned_depth_to_color/image_raw/compressedDepth", Compressed.__msgtype__,
                                   typestore=ts)
        c_info = w.add_connection("/camera/color/camera_info", Info.__msgtype__, typestore=ts)
        for i in range(6):
            ns = int((T0 + i / 15.0) * 1e9)
            hdr = Header(seq=i, stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="camera_color_optical_frame")
            img = cv2.warpAffine(base, np.float32([[1, 0, 2 * i], [0, 1, 0]]), (640, 480))
            ok, jpg = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 80])
            assert ok
            info = Info(header=hdr, height=480, width=640, distortion_model="plumb_bob", D=np.zeros(5),
                        K=np.array([k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1.0]), R=np.eye(3).ravel(),
                        P=np.array([k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1.0, 0]), binning_x=0, binning_y=0,
                        roi=Roi(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
            w.write(c_info, ns, ts.serialize_ros1(info, Info.__msgtype__))
            depth = Compressed(header=hdr, format="16UC1; compressedDepth png",
                               data=np.frombuffer(depth_data, np.uint8))
            w.write(c_depth, ns, ts.serialize_ros1(depth, Compressed.__msgtype__))
            color = Compressed(header=hdr, format="jpeg", data=np.frombuffer(jpg.tobytes(), np.uint8))
            w.write(c_color, ns + 1000, ts.serialize_ros1(color, Compressed.__msgtype__))
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
