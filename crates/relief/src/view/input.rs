//! Input routing: the panel sees every window event first (in `app`); what it leaves goes here,
//! where it becomes the script's events and polled state, the viewer's keys, and camera drags and
//! wheel steps.

use relief_script::{InputEvent, InputState};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::keyboard::{Key, NamedKey};

use super::camera::FlyKeys;
use super::keys::{ViewerKey, button_name, key_name};

/// Pixels of a wheel's pixel delta that make one line step.
const PIXELS_PER_WHEEL_STEP: f32 = 40.0;

/// A pointer motion with a button held, for the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    /// The button the drag began with.
    pub button: MouseButton,
    pub dx: f32,
    pub dy: f32,
    /// Right or middle button, or shift with the left.
    pub pan: bool,
}

/// What an event means beyond the script's input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Routed {
    Key(ViewerKey),
    Drag(Drag),
    /// Wheel steps, positive towards the target.
    Zoom(f32),
}

/// The script's input (polled state and the events for its next update) and the pointer.
#[derive(Debug, Default)]
pub struct Input {
    pub state: InputState,
    events: Vec<InputEvent>,
    cursor: (f32, f32),
    drag: Option<MouseButton>,
    shift: bool,
}

impl Input {
    /// The events since the last update, for the script's next one.
    pub fn take_events(&mut self) -> Vec<InputEvent> {
        std::mem::take(&mut self.events)
    }

    /// Drops the events for the script (while paused, input to it is dropped).
    pub fn drop_events(&mut self) {
        self.events.clear();
    }

    pub fn fly_keys(&self) -> FlyKeys {
        let k = |name: &str| self.state.key_down(name);
        FlyKeys { forward: k("w"), back: k("s"), left: k("a"), right: k("d"), up: k("e"), down: k("q") }
    }

    fn push(&mut self, event: InputEvent) {
        self.state.apply(&event);
        self.events.push(event);
    }

    /// Routes `event`, of which the panel used (`panel_took`) or is typing into a field
    /// (`typing`): what it used goes no further, except releases, which must always end a drag
    /// and a held key.
    pub fn route(&mut self, event: &WindowEvent, panel_took: bool, typing: bool) -> Option<Routed> {
        match event {
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                self.events.push(InputEvent::Resize { width: size.width, height: size.height });
            }
            WindowEvent::Focused(false) => self.state.release_all(),
            WindowEvent::ModifiersChanged(m) => self.shift = m.state().shift_key(),
            WindowEvent::KeyboardInput { event, is_synthetic, .. } => {
                let pressed = event.state == ElementState::Pressed;
                if *is_synthetic {
                    // winit makes these up for keys held when the window gains or loses focus:
                    // the held state is true, but no key was pressed now, so nothing toggles and
                    // no `on_key` fires.
                    if let Some(name) = key_name(&event.logical_key) {
                        self.state.apply(&InputEvent::Key { key: name, pressed });
                    }
                    return None;
                }
                // egui takes Tab and the function keys for its focus moves; they stay the
                // viewer's unless a text field is being typed in.
                let ours = matches!(
                    event.logical_key,
                    Key::Named(
                        NamedKey::Tab
                            | NamedKey::F1
                            | NamedKey::F2
                            | NamedKey::F3
                            | NamedKey::F4
                            | NamedKey::F5
                            | NamedKey::F6
                            | NamedKey::F7
                            | NamedKey::F8
                    )
                );
                if !(pressed && (typing || (panel_took && !ours))) {
                    return self.key(&event.logical_key, pressed, event.repeat).map(Routed::Key);
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                return self.moved(position.x as f32, position.y as f32).map(Routed::Drag);
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let pressed = *state == ElementState::Pressed;
                if pressed && panel_took {
                    return None;
                }
                if pressed {
                    self.drag.get_or_insert(*button);
                } else if self.drag == Some(*button) {
                    self.drag = None;
                }
                self.push(InputEvent::MouseButton { button: button_name(*button).into(), pressed });
            }
            WindowEvent::MouseWheel { delta, .. } if !panel_took => {
                return Some(Routed::Zoom(match delta {
                    MouseScrollDelta::LineDelta(_, y) => *y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / PIXELS_PER_WHEEL_STEP,
                }));
            }
            _ => {}
        }
        None
    }

    /// A key for the script (not its repeats), and the viewer's key it is when newly pressed.
    fn key(&mut self, key: &Key, pressed: bool, repeat: bool) -> Option<ViewerKey> {
        let viewer = ViewerKey::of(key).filter(|_| pressed && !repeat);
        if !repeat && let Some(name) = key_name(key) {
            self.push(InputEvent::Key { key: name, pressed });
        }
        viewer
    }

    fn moved(&mut self, x: f32, y: f32) -> Option<Drag> {
        let (dx, dy) = (x - self.cursor.0, y - self.cursor.1);
        self.cursor = (x, y);
        self.push(InputEvent::MouseMove { x, y });
        let button = self.drag?;
        let pan =
            matches!(button, MouseButton::Right | MouseButton::Middle) || (button == MouseButton::Left && self.shift);
        Some(Drag { button, dx, dy, pan })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_reaches_the_script_and_a_new_press_the_viewer() {
        let mut input = Input::default();
        let f1 = Key::Named(NamedKey::F1);
        assert_eq!(input.key(&f1, true, false), Some(ViewerKey::Help));
        assert_eq!(input.key(&f1, true, true), None, "a repeat toggles nothing");
        assert_eq!(input.key(&f1, false, false), None);
        let names: Vec<_> = input.take_events().into_iter().map(|e| format!("{e:?}")).collect();
        assert_eq!(names.len(), 2, "the press and the release, not the repeat: {names:?}");
        assert_eq!(input.key(&Key::Character("W".into()), true, false), None);
        assert!(input.state.key_down("w") && input.fly_keys().forward);
    }

    #[test]
    fn a_drag_pans_with_the_right_button_or_shift() {
        let mut input = Input::default();
        assert_eq!(input.moved(10.0, 10.0), None, "no button held");
        input.drag = Some(MouseButton::Left);
        assert_eq!(input.moved(13.0, 6.0), Some(Drag { button: MouseButton::Left, dx: 3.0, dy: -4.0, pan: false }));
        input.shift = true;
        assert!(input.moved(14.0, 6.0).is_some_and(|d| d.pan));
        input.shift = false;
        input.drag = Some(MouseButton::Right);
        assert!(input.moved(15.0, 6.0).is_some_and(|d| d.pan && d.dx == 1.0));
    }
}
