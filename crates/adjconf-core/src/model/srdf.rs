//! The part of an SRDF (MoveIt's semantic robot description) that collision
//! checking needs: the `<disable_collisions link1=… link2=…/>` pairs.

use crate::error::{Error, Result};

/// The link pairs whose collisions an SRDF disables, in file order.
pub(crate) fn disabled_pairs(text: &str) -> Result<Vec<(String, String)>> {
    let doc = roxmltree::Document::parse(text).map_err(|e| Error::Parse {
        what: "srdf".into(),
        reason: format!("invalid XML: {e}"),
    })?;
    let mut pairs = Vec::new();
    for n in doc
        .descendants()
        .filter(|n| n.has_tag_name("disable_collisions"))
    {
        let pos = doc.text_pos_at(n.range().start);
        let attr = |name: &str| {
            n.attribute(name)
                .map(str::to_string)
                .ok_or_else(|| Error::Parse {
                    what: "srdf".into(),
                    reason: format!("<disable_collisions> at {pos} has no '{name}' attribute"),
                })
        };
        pairs.push((attr("link1")?, attr("link2")?));
    }
    Ok(pairs)
}
