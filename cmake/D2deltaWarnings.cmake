# d2delta_target_warnings(target): warnings as errors on our own code only.
# Generated code and third-party headers are included as SYSTEM and stay quiet.
function(d2delta_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror
                         -Wshadow -Wconversion -Wno-sign-conversion)
  if(D2DELTA_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined
                           -fno-omit-frame-pointer -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  if(D2DELTA_TSAN)
    target_compile_options(${target} PRIVATE -fsanitize=thread
                           -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=thread)
  endif()
endfunction()
