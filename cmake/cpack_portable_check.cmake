# Read by cpack before it packs (CPACK_PROJECT_CONFIG_FILE): a .deb must run on any machine of its
# architecture, so a build whose programs use -march=native is refused.
if(CPACK_PENDULUM_MARCH_NATIVE)
  message(FATAL_ERROR "pendulum: this build's programs are compiled with -march=native (for this "
          "machine's CPU only); a package needs a portable build: configure a build folder with "
          "-DPENDULUM_NATIVE=OFF and run cpack there")
endif()
