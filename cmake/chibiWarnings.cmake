# Warning and sanitizer flags for chibi's own targets (never added to chibi::chibi itself).
set(CHIBI_SANITIZE "" CACHE STRING "Sanitizers for tests and examples, e.g. address,undefined")
function(chibi_target_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra)
    if(CHIBI_SANITIZE)
      target_compile_options(${target} PRIVATE -fsanitize=${CHIBI_SANITIZE} -fno-omit-frame-pointer
                             -fno-sanitize-recover=all)
      target_link_options(${target} PRIVATE -fsanitize=${CHIBI_SANITIZE})
    endif()
  endif()
endfunction()
