# curb::serving: what a process that serves a constraint backend sets up, shared by curbd and the
# curb CLI (which runs backends in-process and reads curbd's config for its DDS defaults) without
# linking the daemon: curbd's typed config (config/curbd.yaml), backend creation, warm-up and the
# process and thread settings for serving, and where an installed curbd finds its files.
curb_add_server_library(NAME serving SOURCES src/curbd_config.cpp src/backends.cpp src/install_paths.cpp)
target_link_libraries(curb_serving PUBLIC curb::core curb::msgs curb::planner curb::model)
