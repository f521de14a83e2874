# Tool-level tests of batch rendering (docs/render-model.md section 7): they run the built
# `tetcast` tool.
if(TARGET tetcast_tool)
    tetcast_add_gtest(test_batch_render SOURCES batch_render_test.cpp
        LIBS tetcast_render tetcast_core nlohmann_json::nlohmann_json)
endif()
# Hostile input: the malformed cases of docs/robustness.md through the built tool.
if(TARGET tetcast_tool)
    tetcast_add_gtest(test_hostile_input SOURCES hostile_input_test.cpp
        LIBS tetcast_render tetcast_core nlohmann_json::nlohmann_json)
endif()
# The tool under qemu-user as other CPUs, and at each forced instruction-set level.
if(TARGET tetcast_tool)
    tetcast_add_gtest(test_isa_tool SOURCES isa_qemu_test.cpp LIBS tetcast_render tetcast_core)
    # qemu-user cannot run an AddressSanitizer tool (IsaQemu skips there).
    if(TETCAST_SANITIZE MATCHES "address")
        target_compile_definitions(test_isa_tool PRIVATE TETCAST_TOOL_ASAN=1)
    endif()
endif()
