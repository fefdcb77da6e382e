cmake_minimum_required(VERSION 3.12)
project(followme)

find_package(catkin REQUIRED COMPONENTS
  message_generation
  dynamic_reconfigure
  std_msgs
)

catkin_python_setup()

add_message_files(FILES
  TargetStatus.msg
)
add_service_files(FILES
  Calibrate.srv
  Profile.srv
)
generate_messages(DEPENDENCIES std_msgs)

# Live parameters (rqt_reconfigure): followme.cfg.<Name>Config
generate_dynamic_reconfigure_options(
  cfg/Perception.cfg
  cfg/Follower.cfg
  cfg/Gestures.cfg
  cfg/Laser.cfg
)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs dynamic_reconfigure)

# Every executable in scripts/ (thin wrappers around followme.ros.* and tools).
file(GLOB FOLLOWME_SCRIPTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/scripts/*)
list(FILTER FOLLOWME_SCRIPTS EXCLUDE REGEX "\\.(md|txt)$")
catkin_install_python(PROGRAMS ${FOLLOWME_SCRIPTS}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# What the nodes and launch files read at run time, found through the share path
# (followme.package_data.share_path, $(find followme)): configs, the gesture model and its data, the
# launch files, and the simulator's scenario worlds (scenario.launch, sim.launch, make demo). The
# Python package (catkin_python_setup), the generated msg / srv / cfg modules and package.xml are
# installed by catkin itself. `make install-check` proves an install space works without the source.
install(DIRECTORY launch config data
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY test/scenarios
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/test)
# The licenses travel with the models and data they cover.
install(FILES LICENSE THIRD_PARTY_NOTICES.md
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Every test/rostest/*.test is a rostest; adding a file is enough to register it.
  file(GLOB FOLLOWME_ROSTESTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/rostest/*.test)
  foreach(test_file ${FOLLOWME_ROSTESTS})
    add_rostest(${test_file})
  endforeach()
endif()
