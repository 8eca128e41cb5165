# Settings every echoslice target shares: warnings (as errors for our own code) and the
# optional sanitizers. Assertions stay on in release builds (echoslice/io/assert.hpp), so
# NDEBUG does not switch anything of ours off.
function(echoslice_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
    -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
    -Wformat=2 -Wimplicit-fallthrough)
  if(ECHOSLICE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(ECHOSLICE_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=undefined
      # GCC 12 reports false maybe-uninitialized warnings inside libstdc++ (std::regex,
      # std::function) once ASan instruments it.
      -Wno-maybe-uninitialized)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  if(ECHOSLICE_THREAD_SANITIZER)
    target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer
      # GCC 12 warns that it does not model std::atomic_thread_fence (Boost.Asio has some).
      -Wno-maybe-uninitialized -Wno-tsan)
    target_link_options(${target} PRIVATE -fsanitize=thread)
  endif()
  if(ECHOSLICE_FUZZ)
    # Coverage for libFuzzer in every library; the fuzzers link its driver (fuzz/).
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link,address,undefined
      -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()
