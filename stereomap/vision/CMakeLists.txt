# Vision stages (thesis §3.6.1–3.6.4 plus floor removal): disparity levels in, planes out.
stereomap_add_module(vision
  SOURCES
    disparity_bins.cpp
    floor_removal.cpp
    spike_smoothing.cpp
    meld_mask.cpp
    labelling.cpp
    planes.cpp
    vision_stages.cpp
    debug_images.cpp
  DEPS stereomap::core opencv_core opencv_imgproc
  TESTS
    disparity_bins_test.cpp
    floor_removal_test.cpp
    spike_smoothing_test.cpp
    meld_mask_test.cpp
    labelling_test.cpp
    planes_test.cpp
    vision_stages_test.cpp
    debug_images_test.cpp)
