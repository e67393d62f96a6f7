# Shifting moves ?target to its new pose within ?other: it stays placed and attached there.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
INSERT { GRAPH ?world { ?target fa:isPlaced true ; fa:attachedTo ?other } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
}
