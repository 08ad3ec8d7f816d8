# Scene builder: pure geometry, no OpenGL and no Cairo (tested without a context).
add_library(recoil_scene build_scene.cc pistol.cc shapes.cc)
target_link_libraries(recoil_scene PUBLIC recoil_flags recoil_common)
