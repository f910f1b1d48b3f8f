//! Element boxes, pointer (mouse) actions and typing.

use serde_json::{json, Value};

use super::{Element, Rect, WebDriver};

impl WebDriver {
    /// Scrolls `el` into view and returns its box relative to the viewport.
    pub fn rect(&self, el: &Element) -> Rect {
        let v = self.execute(
            "const e = arguments[0];
             e.scrollIntoView({block: 'nearest', inline: 'nearest'});
             const r = e.getBoundingClientRect();
             return [r.left, r.top, r.width, r.height];",
            &[el.to_json()],
        );
        let n = |i: usize| {
            v[i].as_f64()
                .unwrap_or_else(|| panic!("the box of {}: {v}", el.css))
        };
        Rect {
            x: n(0),
            y: n(1),
            width: n(2),
            height: n(3),
        }
    }

    /// A viewport point `(x, y)` inside `el`, `(ex, ey)` CSS pixels from its top-left corner
    /// (scrolling it into view first). Panics if the point is outside the element.
    pub fn point_in(&self, el: &Element, ex: f64, ey: f64) -> (i64, i64) {
        let r = self.rect(el);
        assert!(
            ex >= 0.0 && ey >= 0.0 && ex < r.width && ey < r.height,
            "({ex}, {ey}) is outside {} ({} x {})",
            el.css,
            r.width,
            r.height
        );
        ((r.x + ex).round() as i64, (r.y + ey).round() as i64)
    }

    /// Performs one pointer (mouse) action sequence, then releases every input.
    pub fn pointer_actions(&self, actions: Vec<Value>) {
        self.command(
            "POST",
            "/actions",
            Some(json!({"actions": [{
                "type": "pointer",
                "id": "mouse",
                "parameters": {"pointerType": "mouse"},
                "actions": actions,
            }]})),
        );
        self.command("DELETE", "/actions", None);
    }

    /// A left click at `(ex, ey)` CSS pixels from `el`'s top-left corner.
    pub fn click_at(&self, el: &Element, ex: f64, ey: f64) {
        let (x, y) = self.point_in(el, ex, ey);
        self.pointer_actions(vec![
            json!({"type": "pointerMove", "duration": 0, "origin": "viewport", "x": x, "y": y}),
            json!({"type": "pointerDown", "button": 0}),
            json!({"type": "pause", "duration": 50}),
            json!({"type": "pointerUp", "button": 0}),
        ]);
    }

    /// A left-button drag inside `el` from `from` to `to` (CSS pixels from its top-left corner):
    /// pointerDown, `steps` pointerMoves of `step_ms` each along the segment, pointerUp.
    pub fn drag(&self, el: &Element, from: (f64, f64), to: (f64, f64), steps: usize, step_ms: u64) {
        let (x0, y0) = self.point_in(el, from.0, from.1);
        let (x1, y1) = self.point_in(el, to.0, to.1);
        let mut actions = vec![
            json!({"type": "pointerMove", "duration": 0, "origin": "viewport", "x": x0, "y": y0}),
            json!({"type": "pointerDown", "button": 0}),
        ];
        let steps = steps.max(1);
        for i in 1..=steps {
            let t = i as f64 / steps as f64;
            let x = (x0 as f64 + t * (x1 - x0) as f64).round() as i64;
            let y = (y0 as f64 + t * (y1 - y0) as f64).round() as i64;
            actions.push(json!({
                "type": "pointerMove", "duration": step_ms, "origin": "viewport", "x": x, "y": y
            }));
        }
        actions.push(json!({"type": "pointerUp", "button": 0}));
        self.pointer_actions(actions);
    }

    /// Empties an editable element.
    pub fn clear(&self, el: &Element) {
        self.command("POST", &format!("/element/{}/clear", el.id), None);
    }

    /// Types `text` into `el` (focusing it). `"\u{E007}"` is Enter.
    pub fn send_keys(&self, el: &Element, text: &str) {
        self.command(
            "POST",
            &format!("/element/{}/value", el.id),
            Some(json!({ "text": text })),
        );
    }
}
