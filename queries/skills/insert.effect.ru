# Inserting (or screwing) places ?target on ?other: it is placed and attached to it.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
INSERT { GRAPH ?world { ?target fa:isPlaced true ; fa:attachedTo ?other } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
}
