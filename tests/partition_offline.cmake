# Offline partitioning (docs/parallel.md "Offline partitioning"): `lamina partition --parts N --write DIR` and
# runs with mesh.type = partitioned. equal: the partitioned run equals the in-memory run on 2 and 3 ranks
# (steps.csv, newton.csv, probe and checkpoints to 1e-12, the same mesh fingerprint; restarts across the two
# mesh sources); refuse: a wrong rank count, a missing, truncated, foreign or changed part file, a bad or
# missing manifest: exit status 2 naming the cause; memory: rank 0's start-up growth with the partitioned
# mesh is bounded by its part's size (the in-memory rank 0's is printed and exceeds the bound).
if(TARGET lamina)
  set(LAMINA_OFFLINE_CHECK /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/partition_offline/check_offline.py
      $<TARGET_FILE:lamina> ${CMAKE_SOURCE_DIR}/data/tube.ini)
  foreach(t "equal;2" "equal;3" "refuse;3" "memory;3")
    list(GET t 0 mode)
    list(GET t 1 np)
    set(name partition_offline_${mode})
    if(mode STREQUAL "equal")
      set(name partition_offline_equal_np${np})
    endif()
    add_test(NAME ${name} COMMAND ${LAMINA_OFFLINE_CHECK} ${mode} ${np})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT
      "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROCESSORS 2 TIMEOUT 300)
  endforeach()
endif()
