add_library(recoil_image image.cc png.cc quantize.cc)
target_link_libraries(recoil_image PUBLIC recoil_flags PRIVATE PNG::PNG)
