// make_test_bag DATA OUT.bag [--compressed]: a data set folder as a robot's bag (dataset_bag.h),
// for measuring `run` on a bag against the folder (docs/ros.md, "Speed").

#include <cstring>
#include <iostream>

#include "tests/ros/dataset_bag.h"

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4 || (argc == 4 && std::strcmp(argv[3], "--compressed") != 0)) {
    std::cerr << "usage: make_test_bag DATA OUT.bag [--compressed]\n";
    return 2;
  }
  stereomap::BagEdits edits;
  edits.compressed = argc == 4;
  const stereomap::Status st = stereomap::write_bag_from(argv[1], argv[2], edits);
  if (!st) {
    std::cerr << "make_test_bag: " << st.message() << "\n";
    return 2;
  }
  return 0;
}
