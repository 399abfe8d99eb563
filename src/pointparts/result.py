"""Result objects: the part tree and the decomposition of a point cloud."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._validation import check_labels, query_threads
from .errors import InvalidInputError

__all__ = ["Decomposition", "PartTree", "relabel_sequential", "subtree_sizes", "tree_from_levels"]

# Kelly's (1965) 22 colours of maximum contrast without white and black, the ones that stand
# out best on a white page first.
_PALETTE = np.array([
    (0, 103, 165), (190, 0, 50), (243, 195, 0), (135, 86, 146), (243, 132, 0), (161, 202, 241),
    (0, 136, 86), (230, 143, 172), (194, 178, 128), (132, 132, 130), (249, 147, 121), (96, 78, 151),
    (246, 166, 0), (179, 68, 108), (220, 211, 0), (136, 45, 23), (141, 182, 0), (101, 69, 34),
    (226, 88, 34), (43, 61, 38)], dtype=np.uint8)
TREE_FORMAT = "pointparts-tree"
TREE_VERSION = 1


def relabel_sequential(labels: np.ndarray) -> np.ndarray:
    """Renumber labels to 0..k-1 in order of first appearance.

    Parameters
    ----------
    labels : (n,) int
        Any integer labels.

    Returns
    -------
    (n,) int64
        Labels with the same partition, numbered by first occurrence.

    Examples
    --------
    >>> relabel_sequential(np.array([7, 7, 3, 9, 3])).tolist()
    [0, 0, 1, 2, 1]
    """
    labels = np.asarray(labels)
    if labels.size == 0:
        return labels.astype(np.int64)
    if labels.dtype.kind in "iu" and labels.min() >= 0 and labels.max() < 4 * labels.size:
        # Node ids and the like: the first occurrence of every value in one pass, no sort of n.
        first = np.full(int(labels.max()) + 1, labels.size, dtype=np.int64)
        np.minimum.at(first, labels, np.arange(labels.size))
        present = np.flatnonzero(first < labels.size)
        rank = np.empty(first.size, dtype=np.int64)
        rank[present[np.argsort(first[present], kind="stable")]] = np.arange(present.size)
        return rank[labels]
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.empty(first.size, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(first.size)
    return rank[inverse.ravel()]


@dataclass(frozen=True, eq=False)
class PartTree:
    """Hierarchy of parts, coarse to fine, stored as flat arrays.

    Node 0 is the root (the whole object). Every other node is a part made by splitting
    its parent; the children of a node partition its points.

    Attributes
    ----------
    parent : (n_nodes,) int64
        Parent node of each node, -1 for the root.
    depth : (n_nodes,) int64
        Depth of each node; the root has depth 0.
    size : (n_nodes,) int64
        Number of input points in each node.
    representative : (n_nodes,) int64
        Index (into the input points) of the point that represents each node.
    weight : (n_nodes,) float64
        Priority weight of each node (the paper's eq. 5, see ``hierarchy``).
    point_node : (n_points,) int64
        Leaf node that each input point ends in.
    """

    parent: np.ndarray
    depth: np.ndarray
    size: np.ndarray
    representative: np.ndarray
    weight: np.ndarray
    point_node: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.parent)
        for name in ("depth", "size", "representative", "weight"):
            if len(getattr(self, name)) != n:
                msg = f"PartTree.{name} must have {n} entries, got {len(getattr(self, name))}"
                raise InvalidInputError(msg)
        if n == 0 or self.parent[0] != -1:
            msg = "PartTree node 0 must be the root (parent -1)"
            raise InvalidInputError(msg)
        if n > 1 and not np.all((self.parent[1:] >= 0) & (self.parent[1:] < np.arange(1, n))):
            msg = "PartTree.parent must name an earlier node for every node but the root"
            raise InvalidInputError(msg)
        if len(self.point_node) and (self.point_node.min() < 0 or self.point_node.max() >= n):
            msg = f"PartTree.point_node must hold node ids in 0..{n - 1}"
            raise InvalidInputError(msg)

    @property
    def n_nodes(self) -> int:
        """Number of nodes, root included."""
        return len(self.parent)

    @property
    def n_points(self) -> int:
        """Number of input points."""
        return len(self.point_node)

    @property
    def max_depth(self) -> int:
        """Depth of the deepest node."""
        return int(self.depth.max())

    def children(self, node: int) -> np.ndarray:
        """Node ids of the children of ``node``, in creation order."""
        return np.flatnonzero(self.parent == node)

    def leaves(self) -> np.ndarray:
        """Node ids of the nodes without children, in creation order."""
        has_child = np.zeros(self.n_nodes, dtype=bool)
        has_child[self.parent[self.parent >= 0]] = True
        return np.flatnonzero(~has_child)

    def nodes_at_depth(self, depth: int) -> np.ndarray:
        """Node of every input point when the tree is cut at ``depth``.

        Parameters
        ----------
        depth : int
            Hierarchy level; a point whose leaf is shallower keeps its leaf.

        Returns
        -------
        (n_points,) int64
            For every point, its ancestor of depth ``min(depth, depth of its leaf)``.
        """
        return self._ancestors(depth)[self.point_node]

    def _ancestors(self, depth: int) -> np.ndarray:
        """(n_nodes,) the ancestor of every node at ``depth`` (itself when it is no deeper)."""
        node = np.arange(self.n_nodes)
        for _ in range(self.max_depth):
            deep = self.depth[node] > depth
            if not deep.any():
                break
            node[deep] = self.parent[node[deep]]
        return node

    @functools.cached_property
    def _first_points(self) -> np.ndarray:
        """(n_nodes,) the first point that ends in each node (``n_points`` for none), found once:
        each level's labels are then one gather over the points instead of six passes."""
        first = np.full(self.n_nodes, self.n_points, dtype=np.int64)
        np.minimum.at(first, self.point_node, np.arange(self.n_points))
        return first

    def labels_at_depth(self, depth: int) -> np.ndarray:
        """Contiguous labels (0..k-1, first appearance order) at hierarchy level ``depth``.

        Examples
        --------
        >>> tree = PartTree(parent=np.array([-1, 0, 0, 2, 2]), depth=np.array([0, 1, 1, 2, 2]),
        ...                 size=np.array([4, 1, 3, 1, 2]), representative=np.array([0, 0, 1, 1, 3]),
        ...                 weight=np.ones(5), point_node=np.array([1, 3, 4, 4]))
        >>> tree.labels_at_depth(1).tolist(), tree.labels_at_depth(2).tolist()
        ([0, 1, 1, 1], [0, 1, 2, 2])
        """
        ancestor = self._ancestors(depth)
        first = np.full(self.n_nodes, self.n_points, dtype=np.int64)  # each part's first point
        np.minimum.at(first, ancestor, self._first_points)
        present = np.flatnonzero(first < self.n_points)
        label = np.zeros(self.n_nodes, dtype=np.int64)
        label[present[np.argsort(first[present], kind="stable")]] = np.arange(present.size)
        return label[ancestor][self.point_node]

    def colors(self) -> np.ndarray:
        """An RGB colour per node: parts shown together differ, and a part keeps its colour.

        Colours come from a categorical palette (Kelly's 20 colours of maximum contrast).
        When a part splits, its largest child keeps the part's colour (so a level's picture
        changes only where the parts do); the other children take the first palette colours
        that no part of that level has, so siblings and every part of a level are told apart
        while a level has at most 20 parts (past that, colours repeat as far apart as the
        palette allows).

        Returns
        -------
        (n_nodes, 3) uint8

        Examples
        --------
        >>> tree = PartTree(parent=np.array([-1, 0, 0]), depth=np.array([0, 1, 1]),
        ...                 size=np.array([3, 2, 1]), representative=np.zeros(3, int),
        ...                 weight=np.ones(3), point_node=np.array([1, 1, 2]))
        >>> tree.colors().tolist()
        [[0, 103, 165], [0, 103, 165], [190, 0, 50]]
        """
        slot = np.zeros(self.n_nodes, dtype=np.int64)
        count = len(_PALETTE)
        visible = [0]  # the parts of the current level, as nodes
        for _ in range(int(self.depth.max(initial=0))):  # one level deeper each time
            nxt: list[int] = []
            used: set[int] = set()
            splits = []
            for node in visible:
                kids = self.children(node)
                if len(kids) == 0:
                    nxt.append(node)
                    used.add(int(slot[node]))
                    continue
                kids = kids[np.argsort(-self.size[kids], kind="stable")]  # the largest child first
                slot[kids[0]] = slot[node]
                used.add(int(slot[node]))
                nxt.extend(kids.tolist())
                splits.append(kids[1:])
            cursor = 0
            for rest in splits:
                for kid in rest:
                    free = next((c for c in range(count) if c not in used), None)
                    if free is None:  # more parts than colours: cycle, away from the last ones
                        free = cursor % count
                        cursor += 1
                    slot[kid] = free
                    used.add(free)
            visible = nxt
        return _PALETTE[slot % count]

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (schema in docs/FORMATS.md, ``format`` = "pointparts-tree")."""
        parts = [
            {
                "id": i,
                "parent": int(self.parent[i]),
                "depth": int(self.depth[i]),
                "size": int(self.size[i]),
                "representative": int(self.representative[i]),
                "weight": float(self.weight[i]) if np.isfinite(self.weight[i]) else None,
                "children": self.children(i).tolist(),
            }
            for i in range(self.n_nodes)
        ]
        return {
            "format": TREE_FORMAT,
            "version": TREE_VERSION,
            "n_points": self.n_points,
            "max_depth": self.max_depth,
            "parts": parts,
            "point_node": self.point_node.tolist(),
            "labels_by_depth": {str(d): self.labels_at_depth(d).tolist() for d in range(self.max_depth + 1)},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PartTree:
        """Inverse of :meth:`to_dict`.

        Raises
        ------
        InvalidInputError
            If ``data`` is not a pointparts tree of a known version.
        """
        if not isinstance(data, dict) or data.get("format") != TREE_FORMAT:
            msg = f"not a pointparts part tree (expected format {TREE_FORMAT!r})"
            raise InvalidInputError(msg)
        if data.get("version") != TREE_VERSION:
            msg = f"unsupported part tree version {data.get('version')!r}, expected {TREE_VERSION}"
            raise InvalidInputError(msg)
        try:
            parts = sorted(data["parts"], key=lambda p: p["id"])
            weight = [np.nan if p["weight"] is None else p["weight"] for p in parts]
            return cls(
                parent=np.array([p["parent"] for p in parts], dtype=np.int64),
                depth=np.array([p["depth"] for p in parts], dtype=np.int64),
                size=np.array([p["size"] for p in parts], dtype=np.int64),
                representative=np.array([p["representative"] for p in parts], dtype=np.int64),
                weight=np.array(weight, dtype=np.float64),
                point_node=np.array(data["point_node"], dtype=np.int64),
            )
        except (KeyError, TypeError, ValueError) as exc:
            msg = f"malformed part tree: {exc!r}"
            raise InvalidInputError(msg) from None


@dataclass(frozen=True, eq=False)
class Decomposition:
    """Decomposition of a point cloud into a hierarchy of parts.

    Attributes
    ----------
    labels : (n,) int64
        Final part of every input point, 0..k-1 numbered by first appearance.
    tree : PartTree
        The hierarchy; ``tree.labels_at_depth(d)`` gives the labels of every level.
    membership : (n, k1) float64 or None
        Probability of every point to belong to each child of the first split (the paper's
        Fig. 3b); None when the object was not split.
    boundary_mask : (n,) bool
        Points that lay in the fuzzy band of some split (their label was decided by the
        boundary step rather than by the clustering alone).
    base_indices : (m,) int64
        Input indices of the base points the decomposition ran on.
    patch : (n,) int64
        For every input point, its base point (an index into ``base_indices``).
    normals : (n, 3) float64
        The normals used (given or estimated, outward).
    params : dict
        The options of the run, flat; ``params["method"]`` names the method that ran (None when
        none did: points on one line are one part).
    options : MethodOptions or None
        The options object of the method that ran (``ConvexityOptions``, ``FuzzyOptions``).
    """

    labels: np.ndarray
    tree: PartTree
    membership: np.ndarray | None
    boundary_mask: np.ndarray
    base_indices: np.ndarray
    patch: np.ndarray
    normals: np.ndarray
    params: dict[str, Any] = field(default_factory=dict)
    options: Any = None

    @property
    def n_parts(self) -> int:
        """Number of final parts."""
        return int(self.labels.max()) + 1 if self.labels.size else 0

    @property
    def max_depth(self) -> int:
        """Deepest level of the hierarchy."""
        return self.tree.max_depth

    def labels_at_depth(self, depth: int) -> np.ndarray:
        """Labels (n,) int64 at hierarchy level ``depth``; see :meth:`PartTree.labels_at_depth`."""
        return self.tree.labels_at_depth(depth)

    def level_labels(self) -> np.ndarray:
        """Labels of every level, (max_depth + 1, n) int64; row d is level d."""
        return np.stack([self.labels_at_depth(d) for d in range(self.max_depth + 1)])

    def carried_to(self, points: np.ndarray, normals: np.ndarray | None, keep: np.ndarray,
                   nearest: np.ndarray | None = None) -> Decomposition:
        """This decomposition of ``points[keep]`` carried to every point (n, 3) by its nearest kept point.

        ``normals`` (n, 3) of every point, or None: each point takes its nearest kept point's.
        ``nearest`` (n,) int64, the position in ``keep`` of every point's nearest kept point,
        when it is known already (copies of a kept point).
        """
        if nearest is None:
            from scipy.spatial import cKDTree

            nearest = cKDTree(points[keep]).query(points, workers=query_threads())[1]
        tree = self.tree
        point_node = tree.point_node[nearest]
        full = PartTree(parent=tree.parent, depth=tree.depth, size=subtree_sizes(tree.parent, point_node),
                        representative=keep[tree.representative], weight=tree.weight, point_node=point_node)
        membership = None if self.membership is None else self.membership[nearest]
        normals = self.normals[nearest] if normals is None else normals
        return Decomposition(labels=relabel_sequential(point_node), tree=full, membership=membership,
                             boundary_mask=self.boundary_mask[nearest], base_indices=keep[self.base_indices],
                             patch=self.patch[nearest], normals=normals, params=self.params,
                             options=self.options)


def tree_from_levels(levels: Any) -> PartTree:
    """Rebuild a part tree from the labels of every hierarchy level.

    Parameters
    ----------
    levels : (n_levels, n) int
        Row d holds the labels at level d (as written in the ``level_<d>`` columns of a
        result PLY, or by :meth:`Decomposition.level_labels`); row 0 may be omitted when
        every point is in one part. Levels must nest: the points of a level-d part all lie
        in one level-(d-1) part. A part whose points are the same at the next level is not
        split again (it stays a leaf), as in :meth:`PartTree.nodes_at_depth`.

    Returns
    -------
    PartTree
        Nodes in level order, children in order of their first point. ``representative``
        is the first point of each part and ``weight`` is NaN (neither is in the labels).

    Raises
    ------
    InvalidInputError
        If ``levels`` is not a 2-D integer array with at least one point, or the levels do
        not nest.

    Examples
    --------
    >>> tree = tree_from_levels([[0, 0, 0, 0], [0, 0, 1, 1], [0, 0, 1, 2]])
    >>> tree.parent.tolist(), tree.depth.tolist(), tree.size.tolist()
    ([-1, 0, 0, 2, 2], [0, 1, 1, 2, 2], [4, 2, 2, 1, 1])
    >>> tree.labels_at_depth(2).tolist()
    [0, 0, 1, 2]
    """
    arr = np.asarray(levels)
    if arr.ndim != 2 or arr.shape[1] == 0:
        msg = f"levels must have shape (n_levels, n) with n >= 1, got {arr.shape}"
        raise InvalidInputError(msg)
    rows = [check_labels(row, arr.shape[1], name=f"levels[{d}]") for d, row in enumerate(arr)]
    if np.unique(rows[0]).size > 1:
        rows.insert(0, np.zeros(arr.shape[1], dtype=np.int64))
    n = arr.shape[1]
    parent, depth, size, rep = [-1], [0], [n], [0]
    node = np.zeros(n, dtype=np.int64)  # current node of every point
    for d, row in enumerate(rows[1:], start=1):
        # Group the points by (current node, label at this level), in order of first point.
        pairs = np.stack([node, row], axis=1)
        _, first, inverse = np.unique(pairs, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.ravel()
        _, label_first, label_inverse = np.unique(row, return_index=True, return_inverse=True)
        # Nesting: each label of this level must occur under one node only.
        owners = np.unique(np.stack([label_inverse.ravel(), node], axis=1), axis=0)
        if len(owners) != len(label_first):
            split = owners[np.flatnonzero(np.diff(owners[:, 0]) == 0)[0], 0]
            msg = (f"levels do not nest: label {row[label_first[split]]} of level {d} spans "
                   f"several parts of level {d - 1}")
            raise InvalidInputError(msg)
        n_groups_of = np.bincount(node[first], minlength=len(parent))
        new_node = node.copy()
        for g in np.argsort(first, kind="stable"):
            owner = int(node[first[g]])
            if n_groups_of[owner] == 1:
                continue  # not split at this level: the part stays a leaf
            members = inverse == g
            parent.append(owner)
            depth.append(d)
            size.append(int(members.sum()))
            rep.append(int(first[g]))
            new_node[members] = len(parent) - 1
        node = new_node
    return PartTree(
        parent=np.array(parent, dtype=np.int64),
        depth=np.array(depth, dtype=np.int64),
        size=np.array(size, dtype=np.int64),
        representative=np.array(rep, dtype=np.int64),
        weight=np.full(len(parent), np.nan),
        point_node=node,
    )


def subtree_sizes(parent: np.ndarray, point_node: np.ndarray) -> np.ndarray:
    """Points under every node (n_nodes,) int64: leaves counted, then summed up the tree.

    ``parent`` (n_nodes,) must list children after their parents, as :class:`PartTree` does.

    Examples
    --------
    >>> subtree_sizes(np.array([-1, 0, 0]), np.array([1, 1, 2])).tolist()
    [3, 2, 1]
    """
    size = np.bincount(point_node, minlength=len(parent)).astype(np.int64)
    for node in range(len(parent) - 1, 0, -1):
        size[parent[node]] += size[node]
    return size
