# evtms's own DCP test master, on DCPLib's master API (built by tools/dcp/check.sh in a
# temporary folder against a DCPLib installed there).
cmake_minimum_required(VERSION 3.5)
project(evtms_dcp_master CXX)
set(CMAKE_CXX_STANDARD 14)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# DCPLib's own find modules (Asio, libzip) come with its sources
if(DCPLIB_SOURCE_DIR)
  list(APPEND CMAKE_MODULE_PATH "${DCPLIB_SOURCE_DIR}/cmake")
endif()
find_package(DCPLib REQUIRED)
find_package(Threads REQUIRED)
find_package(XercesC REQUIRED)
find_package(ASIO REQUIRED)
add_executable(evtms_dcp_master main.cpp)
target_link_libraries(evtms_dcp_master DCPLib::Ethernet DCPLib::Master DCPLib::Xml Threads::Threads)
