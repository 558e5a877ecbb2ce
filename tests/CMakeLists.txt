add_subdirectory(unit)
# Integration, interop and benchmark targets need curbd and the curb tool (the server side).
if(CURB_BUILD_SERVER)
  add_subdirectory(integration)
  add_subdirectory(interop)
  add_subdirectory(bench)
endif()
