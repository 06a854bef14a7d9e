# One folder = one namespace = one target. Heavy third-party headers stay PRIVATE.
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(image)
add_subdirectory(scene)
add_subdirectory(nav)
add_subdirectory(render)
add_subdirectory(viz)
add_subdirectory(sim)
