# Releasing: ?arm holds nothing any more.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
DELETE { GRAPH ?world { ?arm fa:holds ?part } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
  GRAPH ?world { ?arm fa:holds ?part }
}
