# io depends on mapping (for the .cd/.sd records and grid export) and on stereo (the calibration
# type it reads and writes, the rectifier its rectifying source applies), never the reverse.
stereomap_add_module(io
  SOURCES images.cpp calib.cpp calib_checks.cpp camera_info.cpp opencv_calib.cpp ros_map.cpp
          kitti.cpp video_source.cpp plane_data.cpp sonar_data.cpp map_export.cpp map_merge.cpp
          dataset.cpp eval_inputs.cpp distance_samples.cpp thumbnail.cpp csv.cpp
          frame_source.cpp dataset_source.cpp rectifying_source.cpp
  DEPS stereomap::core stereomap::stereo stereomap::mapping opencv_core opencv_imgproc opencv_imgcodecs
       opencv_videoio opencv_calib3d yaml-cpp
  TESTS images_test.cpp calib_test.cpp calib_formats_test.cpp ros_map_test.cpp kitti_test.cpp
        video_source_test.cpp plane_data_test.cpp sonar_data_test.cpp map_export_test.cpp
        map_merge_test.cpp dataset_test.cpp eval_inputs_test.cpp distance_samples_test.cpp
        thumbnail_test.cpp csv_test.cpp frame_source_test.cpp dataset_source_test.cpp
        rectifying_source_test.cpp)
