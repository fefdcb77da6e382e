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
)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs dynamic_reconfigure)

# Every executable in scripts/ (thin wrappers around followme.ros.* and tools).
file(GLOB FOLLOWME_SCRIPTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/scripts/*)
list(FILTER FOLLOWME_SCRIPTS EXCLUDE REGEX "\\.(md|txt)$")
catkin_install_python(PROGRAMS ${FOLLOWME_SCRIPTS}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch config data
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Every test/rostest/*.test is a rostest; adding a file is enough to register it.
  file(GLOB FOLLOWME_ROSTESTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/rostest/*.test)
  foreach(test_file ${FOLLOWME_ROSTESTS})
    add_rostest(${test_file})
  endforeach()
endif()
