# The fleet over MQTT (docs/fleet.md): built only where libmosquitto is (see the top
# CMakeLists.txt); `run --publish`, `master` and `fleet-sim` come with it.
if(NOT TARGET PkgConfig::libmosquitto)
  return()
endif()
stereomap_add_module(fleet
  SOURCES messages.cpp client.cpp publisher.cpp master.cpp
  DEPS stereomap::core stereomap::io stereomap::mapping PkgConfig::libmosquitto
       nlohmann_json::nlohmann_json Threads::Threads
  TESTS messages_test.cpp master_test.cpp publisher_test.cpp)
