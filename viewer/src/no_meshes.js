// Stands in for three's STLLoader and ColladaLoader, which urdf-loader imports for mesh files:
// view.html loads nothing (offline), so a link with a mesh visual is drawn as a capsule instead
// (main.js) and the loaders' code stays out of the bundle. Bundled by esbuild's --alias.
export class STLLoader {
  constructor() { throw new Error('itasc view: mesh files are not loaded (offline page)'); }
}
export class ColladaLoader {
  constructor() { throw new Error('itasc view: mesh files are not loaded (offline page)'); }
}
