//! The names scripts see for keys and mouse buttons: lower case, a character as itself (`"w"`,
//! `"1"`), named keys as in docs/lua-api.md ("Input"); and the viewer's own keys.

use winit::event::MouseButton;
use winit::keyboard::{Key, NamedKey};

/// The key's name, or `None` for keys with no name a script can use (dead keys, IME).
pub fn key_name(key: &Key) -> Option<String> {
    match key {
        Key::Character(c) => Some(c.to_lowercase()),
        Key::Named(named) => named_key(*named).map(str::to_owned),
        _ => None,
    }
}

fn named_key(key: NamedKey) -> Option<&'static str> {
    Some(match key {
        NamedKey::Space => "space",
        NamedKey::Enter => "enter",
        NamedKey::Escape => "escape",
        NamedKey::Tab => "tab",
        NamedKey::Backspace => "backspace",
        NamedKey::Delete => "delete",
        NamedKey::ArrowLeft => "left",
        NamedKey::ArrowRight => "right",
        NamedKey::ArrowUp => "up",
        NamedKey::ArrowDown => "down",
        NamedKey::Shift => "shift",
        NamedKey::Control => "control",
        NamedKey::Alt => "alt",
        NamedKey::Home => "home",
        NamedKey::End => "end",
        NamedKey::PageUp => "pageup",
        NamedKey::PageDown => "pagedown",
        NamedKey::F1 => "f1",
        NamedKey::F2 => "f2",
        NamedKey::F3 => "f3",
        NamedKey::F4 => "f4",
        NamedKey::F5 => "f5",
        NamedKey::F6 => "f6",
        NamedKey::F7 => "f7",
        NamedKey::F8 => "f8",
        NamedKey::F9 => "f9",
        NamedKey::F10 => "f10",
        NamedKey::F11 => "f11",
        NamedKey::F12 => "f12",
        _ => return None,
    })
}

/// The viewer's own keys (see `ui::KEYS`). They reach the script too: the few letters are camera
/// keys and P; what changes the picture is on F1–F8, which games rarely use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewerKey {
    /// Esc.
    Quit,
    /// Tab.
    Panel,
    /// F1 or H.
    Help,
    /// F2.
    NormalMaps,
    /// F3.
    SurfaceDetail,
    /// F4.
    View,
    /// F5.
    Shading,
    /// F6.
    Pipeline,
    /// F7.
    NextCamera,
    /// F8.
    Pause,
    /// P.
    Screenshot,
    /// F.
    FrameScene,
    /// C.
    Fly,
    /// R.
    ReleaseCamera,
}

impl ViewerKey {
    /// The viewer's key `key` is, if any; letters in either case.
    pub fn of(key: &Key) -> Option<Self> {
        Some(match key {
            Key::Named(named) => match named {
                NamedKey::Escape => Self::Quit,
                NamedKey::Tab => Self::Panel,
                NamedKey::F1 => Self::Help,
                NamedKey::F2 => Self::NormalMaps,
                NamedKey::F3 => Self::SurfaceDetail,
                NamedKey::F4 => Self::View,
                NamedKey::F5 => Self::Shading,
                NamedKey::F6 => Self::Pipeline,
                NamedKey::F7 => Self::NextCamera,
                NamedKey::F8 => Self::Pause,
                _ => return None,
            },
            Key::Character(c) => match c.to_lowercase().as_str() {
                "h" => Self::Help,
                "p" => Self::Screenshot,
                "f" => Self::FrameScene,
                "c" => Self::Fly,
                "r" => Self::ReleaseCamera,
                _ => return None,
            },
            _ => return None,
        })
    }
}

pub fn button_name(button: MouseButton) -> &'static str {
    match button {
        MouseButton::Left => "left",
        MouseButton::Right => "right",
        MouseButton::Middle => "middle",
        MouseButton::Back => "back",
        MouseButton::Forward => "forward",
        MouseButton::Other(_) => "other",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_lower_case() {
        assert_eq!(key_name(&Key::Character("W".into())).as_deref(), Some("w"));
        assert_eq!(key_name(&Key::Named(NamedKey::Space)).as_deref(), Some("space"));
        assert_eq!(key_name(&Key::Named(NamedKey::ArrowLeft)).as_deref(), Some("left"));
        assert_eq!(key_name(&Key::Named(NamedKey::Hyper)), None);
        assert_eq!(button_name(MouseButton::Right), "right");
    }

    #[test]
    fn viewer_keys_are_found_in_either_case_and_f1_is_h() {
        let key = |c: &str| ViewerKey::of(&Key::Character(c.into()));
        assert_eq!(ViewerKey::of(&Key::Named(NamedKey::F1)), Some(ViewerKey::Help));
        assert_eq!(key("h"), Some(ViewerKey::Help));
        assert_eq!(key("P"), Some(ViewerKey::Screenshot));
        assert_eq!(ViewerKey::of(&Key::Named(NamedKey::F8)), Some(ViewerKey::Pause));
        assert_eq!(ViewerKey::of(&Key::Named(NamedKey::F9)), None);
        assert_eq!(key("w"), None, "the fly keys are held, not pressed, and read from the input state");
    }
}
