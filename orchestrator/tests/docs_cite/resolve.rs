//! A resolver of Rust item paths over the workspace's sources, for the docs test: it reads
//! every crate's modules with `syn` (files and inline modules, `pub use` re-exports, impl
//! blocks, enum variants and struct fields) and says whether `crate::module::Item::member`
//! names something that exists. It resolves what the docs cite; it is not a compiler (no
//! macros expanded, no trait resolution), so a member is found on a type when any impl
//! block of a type of that name in the crate defines it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// What one module defines and re-exports.
#[derive(Default)]
struct Module {
    /// Items defined here (functions, types, constants, statics, macros, traits).
    items: BTreeSet<String>,
    /// Child modules, by name.
    children: BTreeMap<String, Module>,
    /// `pub use` re-exports: the name they introduce and the path they point at.
    uses: Vec<(String, Vec<String>)>,
    /// `pub use path::*`.
    globs: Vec<Vec<String>>,
}

/// One crate of the workspace.
struct Crate {
    root: Module,
    index: TypeIndex,
}

/// What a crate's types have, whichever module defines them.
#[derive(Default)]
struct TypeIndex {
    /// Members (methods, associated items, variants, fields) by type name.
    members: BTreeMap<String, BTreeSet<String>>,
    /// Type aliases and the type they name (`type Uav = AgentModel<..>`: `Uav` → `AgentModel`).
    aliases: BTreeMap<String, String>,
}

/// Every library crate of the workspace, by the name code uses (`fmi2_model`).
pub struct Workspace {
    crates: BTreeMap<String, Crate>,
}

impl Workspace {
    /// Reads the crates under `repo` (each `Cargo.toml` with a `src/lib.rs` beside it).
    pub fn load(repo: &Path) -> Workspace {
        let mut crates = BTreeMap::new();
        for manifest in manifests(repo) {
            let dir = manifest.parent().unwrap();
            let lib = dir.join("src/lib.rs");
            if !lib.is_file() {
                continue;
            }
            let text = std::fs::read_to_string(&manifest).unwrap();
            let Some(name) = package_name(&text) else { continue };
            let mut index = TypeIndex::default();
            let root = read_module_file(&lib, &dir.join("src"), &mut index);
            crates.insert(name.replace('-', "_"), Crate { root, index });
        }
        Workspace { crates }
    }

    /// Whether `name` is one of the workspace's crates.
    pub fn has_crate(&self, name: &str) -> bool {
        self.crates.contains_key(name)
    }

    /// Whether some crate has a type `ty` with member `member` (for `Type::member` citations
    /// without a crate), `None` when no crate defines a type of that name.
    pub fn type_member(&self, ty: &str, member: &str) -> Option<bool> {
        // an alias may name a type of another crate (`fmu_uav::Uav` = `fmu_agent::AgentModel<..>`)
        let ty = self
            .crates
            .values()
            .find_map(|c| c.index.aliases.get(ty))
            .map_or(ty, String::as_str);
        let mut known = false;
        for c in self.crates.values() {
            if let Some(m) = c.index.members.get(ty) {
                known = true;
                if m.contains(member) {
                    return Some(true);
                }
            }
        }
        known.then_some(false)
    }

    /// Whether `path` (`crate::module::Item` or `crate::module::Item::member`) exists.
    pub fn resolves(&self, path: &[&str]) -> bool {
        let Some(c) = self.crates.get(path[0]) else {
            return false;
        };
        let segs: Vec<String> = path[1..].iter().map(|s| s.to_string()).collect();
        self.resolve_in(c, &[], &segs, 0)
    }

    fn module<'c>(c: &'c Crate, at: &[String]) -> Option<&'c Module> {
        let mut m = &c.root;
        for s in at {
            m = m.children.get(s)?;
        }
        Some(m)
    }

    /// Resolves `rest` starting in module `at` of crate `c`.
    fn resolve_in(&self, c: &Crate, at: &[String], rest: &[String], depth: usize) -> bool {
        if depth > 16 {
            return false;
        }
        let Some(m) = Self::module(c, at) else {
            return false;
        };
        let Some((first, tail)) = rest.split_first() else {
            return true;
        };
        if m.children.contains_key(first) {
            let mut next = at.to_vec();
            next.push(first.clone());
            return self.resolve_in(c, &next, tail, depth + 1);
        }
        if m.items.contains(first) {
            return match tail {
                [] => true,
                [member] => self.type_member(first, member) == Some(true),
                _ => false,
            };
        }
        for (name, target) in &m.uses {
            if name == first && self.follow(c, at, target, tail, depth) {
                return true;
            }
        }
        m.globs.iter().any(|g| {
            let mut target = g.clone();
            target.push(first.clone());
            self.follow(c, at, &target, tail, depth)
        })
    }

    /// Follows a `use` path written in module `at`, then resolves `tail` from where it leads.
    fn follow(&self, c: &Crate, at: &[String], target: &[String], tail: &[String], depth: usize) -> bool {
        let (base, path): (Vec<String>, &[String]) = match target.first().map(String::as_str) {
            Some("crate") => (Vec::new(), &target[1..]),
            Some("self") => (at.to_vec(), &target[1..]),
            Some("super") => {
                let mut b = at.to_vec();
                let mut p = target;
                while p.first().map(String::as_str) == Some("super") {
                    b.pop();
                    p = &p[1..];
                }
                (b, p)
            }
            Some(other) if self.crates.contains_key(other) => {
                let full: Vec<String> = target[1..].iter().chain(tail).cloned().collect();
                return self.resolve_in(&self.crates[other], &[], &full, depth + 1);
            }
            Some(other) if Self::module(c, at).is_some_and(|m| m.children.contains_key(other)) => {
                (at.to_vec(), target)
            }
            // a path into another crate (std, the `fmi` crate, ...): taken as it is written
            Some(_) => return true,
            None => return false,
        };
        let full: Vec<String> = path.iter().chain(tail).cloned().collect();
        self.resolve_in(c, &base, &full, depth + 1)
    }
}

fn manifests(repo: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![repo.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir()
                && !name.starts_with('.')
                && !["target", "out", "node_modules"].contains(&name.as_str())
            {
                stack.push(p);
            } else if name == "Cargo.toml" && dir != repo {
                out.push(p);
            }
        }
    }
    out
}

fn package_name(manifest: &str) -> Option<String> {
    let v: toml::Value = manifest.parse().ok()?;
    Some(v.get("package")?.get("name")?.as_str()?.to_string())
}

/// Reads the module in `file`, whose child modules live in `dir`.
fn read_module_file(file: &Path, dir: &Path, index: &mut TypeIndex) -> Module {
    let text = std::fs::read_to_string(file).unwrap_or_default();
    let Ok(ast) = syn::parse_file(&text) else {
        panic!("{} does not parse", file.display());
    };
    read_items(&ast.items, dir, index)
}

fn read_items(items: &[syn::Item], dir: &Path, index: &mut TypeIndex) -> Module {
    let mut m = Module::default();
    for item in items {
        match item {
            syn::Item::Mod(md) => {
                let name = md.ident.to_string();
                let child = match &md.content {
                    Some((_, inner)) => read_items(inner, &dir.join(&name), index),
                    None => {
                        let flat = dir.join(format!("{name}.rs"));
                        let nested = dir.join(&name).join("mod.rs");
                        let file = if flat.is_file() { flat } else { nested };
                        read_module_file(&file, &dir.join(&name), index)
                    }
                };
                m.children.insert(name, child);
            }
            syn::Item::Fn(f) => {
                m.items.insert(f.sig.ident.to_string());
            }
            syn::Item::Struct(s) => {
                let name = s.ident.to_string();
                let fields = index.members.entry(name.clone()).or_default();
                fields.extend(
                    s.fields
                        .iter()
                        .filter_map(|f| f.ident.as_ref().map(|i| i.to_string())),
                );
                m.items.insert(name);
            }
            syn::Item::Enum(e) => {
                let name = e.ident.to_string();
                index
                    .members
                    .entry(name.clone())
                    .or_default()
                    .extend(e.variants.iter().map(|v| v.ident.to_string()));
                m.items.insert(name);
            }
            syn::Item::Union(u) => {
                m.items.insert(u.ident.to_string());
            }
            syn::Item::Trait(t) => {
                let name = t.ident.to_string();
                let set = index.members.entry(name.clone()).or_default();
                for ti in &t.items {
                    match ti {
                        syn::TraitItem::Fn(f) => set.insert(f.sig.ident.to_string()),
                        syn::TraitItem::Const(c) => set.insert(c.ident.to_string()),
                        syn::TraitItem::Type(t) => set.insert(t.ident.to_string()),
                        _ => false,
                    };
                }
                m.items.insert(name);
            }
            syn::Item::Type(t) => {
                // an alias has the members of what it names (`type Uav = AgentModel<..>`)
                if let syn::Type::Path(tp) = &*t.ty {
                    if let Some(last) = tp.path.segments.last() {
                        index.aliases.insert(t.ident.to_string(), last.ident.to_string());
                    }
                }
                m.items.insert(t.ident.to_string());
            }
            syn::Item::Const(c) => {
                m.items.insert(c.ident.to_string());
            }
            syn::Item::Static(s) => {
                m.items.insert(s.ident.to_string());
            }
            syn::Item::Macro(mac) => {
                if let Some(i) = &mac.ident {
                    m.items.insert(i.to_string());
                }
            }
            syn::Item::Impl(imp) => {
                if let syn::Type::Path(tp) = &*imp.self_ty {
                    if let Some(last) = tp.path.segments.last() {
                        let set = index.members.entry(last.ident.to_string()).or_default();
                        for ii in &imp.items {
                            match ii {
                                syn::ImplItem::Fn(f) => set.insert(f.sig.ident.to_string()),
                                syn::ImplItem::Const(c) => set.insert(c.ident.to_string()),
                                syn::ImplItem::Type(t) => set.insert(t.ident.to_string()),
                                _ => false,
                            };
                        }
                    }
                }
            }
            // a private import names nothing a reader can reach through this module
            syn::Item::Use(u) if !matches!(u.vis, syn::Visibility::Inherited) => {
                read_use(&u.tree, &mut Vec::new(), &mut m)
            }
            _ => {}
        }
    }
    m
}

/// Collects the names a `pub use` tree introduces.
fn read_use(tree: &syn::UseTree, prefix: &mut Vec<String>, m: &mut Module) {
    match tree {
        syn::UseTree::Path(p) => {
            prefix.push(p.ident.to_string());
            read_use(&p.tree, prefix, m);
            prefix.pop();
        }
        syn::UseTree::Name(n) => {
            let name = n.ident.to_string();
            if name == "self" {
                if let Some(last) = prefix.last() {
                    m.uses.push((last.clone(), prefix.clone()));
                }
            } else {
                let mut target = prefix.clone();
                target.push(name.clone());
                m.uses.push((name, target));
            }
        }
        syn::UseTree::Rename(r) => {
            let mut target = prefix.clone();
            target.push(r.ident.to_string());
            m.uses.push((r.rename.to_string(), target));
        }
        syn::UseTree::Glob(_) => m.globs.push(prefix.clone()),
        syn::UseTree::Group(g) => {
            for t in &g.items {
                read_use(t, prefix, m);
            }
        }
    }
}
