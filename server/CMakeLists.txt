# The world: scenes, rendering, motion models and the simulator. Depends only on common/.
add_subdirectory(scene)
add_subdirectory(nav)
add_subdirectory(motion)
add_subdirectory(render)
add_subdirectory(sim)
add_subdirectory(service)
