#include "echoslice/render/window/window_ui.hpp"

#include <stdexcept>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

namespace echoslice::render {

WindowUi::WindowUi(WindowContext& window) {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini written into the working folder
  ImGui::StyleColorsDark();
  // install_callbacks: ImGui chains the window's own input callbacks.
  if (!ImGui_ImplGlfw_InitForOpenGL(static_cast<GLFWwindow*>(window.native_handle()), true) ||
      !ImGui_ImplOpenGL3_Init("#version 450")) {
    ImGui::DestroyContext();
    throw std::runtime_error("Dear ImGui: cannot initialise its GLFW/OpenGL 3 backends");
  }
}

WindowUi::~WindowUi() {
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
}

void WindowUi::begin_frame() {
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
}

void WindowUi::end_frame() {
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

bool WindowUi::wants_mouse() const { return ImGui::GetIO().WantCaptureMouse; }
bool WindowUi::wants_keyboard() const { return ImGui::GetIO().WantCaptureKeyboard; }

}  // namespace echoslice::render
