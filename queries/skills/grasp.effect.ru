# Grasping: ?arm now holds ?target.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
INSERT { GRAPH ?world { ?arm fa:holds ?target } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
}
